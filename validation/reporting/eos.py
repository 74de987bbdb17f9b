"""The external check of the engine: the hard-disc pressure from the `Pressure`
observer against published equations of state."""

from __future__ import annotations

import math
import re

from .folders import Study, folder, study
from .stats import Z_ONE, fmt, z_diff

EOS = [("eos-hard-discs-045", 0.45), ("eos-hard-discs-060", 0.60), ("eos-hard-discs-0698", 0.698)]
EOS_FINITE = "eos-hard-discs-0698-n4096"
# Engel, Anderson, Glotzer, Isobe, Bernard and Krauth, PRE 87, 042134
# (2013), as HOOMD-blue's validation quotes it: beta P sigma^2 at 0.698.
ENGEL_0698 = (9.1709, 0.0002)


def henderson(phi: float) -> float:
    return (1 + phi**2 / 8) / (1 - phi) ** 2


def liu(phi: float) -> float:
    return (1 + phi**2 / 8 + phi**3 / 18 - 4 * phi**4 / 21) / (1 - phi) ** 2


def pressure_of(s: Study) -> dict:
    return s.summary["points"][0]["observers"]["Pressure"]


def eos_rows() -> list[tuple[str, float, dict | None, Study | None]]:
    rows = []
    for name, phi in EOS + [(EOS_FINITE, 0.698)]:
        s = study(name)
        rows.append((name, phi, pressure_of(s) if s else None, s))
    return rows


def eos_reference(phi: float, p: dict) -> list[tuple[str, float, float]]:
    """(source, βPσ², its error) to compare with at `phi`."""
    rho = p["density"]
    if phi == 0.698:
        return [("Engel et al. 2013", *ENGEL_0698)]
    # Liu's fit to simulations first (the verdict's reference); Henderson's
    # closed form, about 0.3% high at 0.45, second
    return [("Liu 2020", rho * liu(phi), 0.0), ("Henderson", rho * henderson(phi), 0.0)]


def block_eos() -> str:
    rows = [
        "| area fraction | N | replicas | βPσ² | reference | difference (SE) | folder |",
        "|---|---|---|---|---|---|---|",
    ]
    notes = []
    for name, phi, p, s in eos_rows():
        if p is None:
            rows.append(f"| {phi:.3g} | — | — | not run yet | — | — | `{name}/` |")
            continue
        n = _discs(s)
        for k, (src, ref, err) in enumerate(eos_reference(phi, p)):
            z = z_diff((p["beta_p"], p["beta_p_stderr"]), (ref, err))
            if k == 0:
                lead = f"| {phi:.3g} | {n} | {p['replicas']} | {fmt(p['beta_p'], p['beta_p_stderr'], 4)} |"
                folder = f"`{name}/`"
            else:
                lead, folder = "| | | | |", ""
            rows.append(f"{lead} {src} {ref:.4f} | {z:+.1f} | {folder} |")
        notes.append(f"- {s.provenance()}")
    big, small = study(EOS[-1][0]), study(EOS_FINITE)
    if big and small:
        a, b = pressure_of(big), pressure_of(small)
        d = (b["beta_p"] - a["beta_p"], math.hypot(a["beta_p_stderr"], b["beta_p_stderr"]))
        notes.append(
            f"- Finite size at 0.698: {_discs(small)} discs minus {_discs(big)} give "
            f"{fmt(*d, 4)} ({d[0] / d[1]:+.1f} SE): no effect at this precision."
            if abs(d[0]) < Z_ONE * d[1]
            else f"- Finite size at 0.698: {_discs(small)} discs minus {_discs(big)} give {fmt(*d, 4)} ({d[0] / d[1]:+.1f} SE)."
        )
    return "\n".join(rows + [""] + notes) if notes else "\n".join(rows)


def _discs(s: Study) -> int:
    text = (folder(s.name) / "scenario.toml").read_text()
    try:
        import tomllib  # Python 3.11 and later
    except ImportError:  # the resolved scenario writes `count = N` in each [[particles]]
        return sum(int(m) for m in re.findall(r"^count = (\d+)$", text, re.M))
    return sum(p["count"] for p in tomllib.loads(text)["particles"])


def claims() -> list[str]:
    rows = []
    for name, phi, p, s in eos_rows():
        if p is None or name == EOS_FINITE:
            continue
        src, ref, err = eos_reference(phi, p)[0]
        z = z_diff((p["beta_p"], p["beta_p_stderr"]), (ref, err))
        rel = p["beta_p"] / ref - 1
        verdict = "agrees" if abs(z) < Z_ONE else f"differs by {100 * rel:+.2f}% ({z:+.1f} SE)"
        rows.append(
            f"| (external check) hard-disc βPσ² at φ = {phi}: {src} {ref:.4f} | "
            f"{fmt(p['beta_p'], p['beta_p_stderr'], 4)} ({z:+.1f} SE) | {verdict} | `{name}/` |"
        )
    return rows


BLOCKS = {"eos": block_eos}
