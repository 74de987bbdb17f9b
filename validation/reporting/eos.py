"""The external check of the engine: the hard-disc pressure from the `Pressure`
observer against published equations of state."""

from __future__ import annotations

import math
import re

from .folders import Study, folder, study
from .stats import Z_ONE, fmt, z_diff

EOS = [("eos-hard-discs-045", 0.45), ("eos-hard-discs-060", 0.60), ("eos-hard-discs-0698", 0.698)]
# Smaller boxes at 0.698, to judge the finite-size effect of 16,384 discs.
EOS_FINITE = ["eos-hard-discs-0698-n4096", "eos-hard-discs-0698-n1024"]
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
    for name, phi in EOS + [(f, 0.698) for f in EOS_FINITE]:
        s = study(name)
        rows.append((name, phi, pressure_of(s) if s else None, s))
    return rows


def eos_reference(phi: float, p: dict) -> list[tuple[str, float, float]]:
    """(source, βPσ², its error) to compare with at `phi`."""
    rho = p["density"]
    if phi == 0.698:
        return [("Engel et al. 2013", *ENGEL_0698)]
    # Liu's fit to simulations first (the verdict's reference, taken as
    # exact); Henderson's closed form, 0.3% above it at 0.45 and 1.2% at 0.60,
    # second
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
    big = study(EOS[-1][0])
    for small in filter(None, map(study, EOS_FINITE)):
        if big is not None:
            notes.append(finite_size_note(big, small))
    return "\n".join(rows + [""] + notes) if notes else "\n".join(rows)


def finite_size_note(big: Study, small: Study) -> str:
    """The smaller box's pressure minus the larger's; the shift at the larger
    box that a `1/N` law gives, `(P_small − P_big)/(N_big/N_small − 1)`;
    and the large-`N` value it extrapolates to, against Engel's."""
    a, b = pressure_of(big), pressure_of(small)
    n_big, n_small = _discs(big), _discs(small)
    (pa, sa), (pb, sb) = (a["beta_p"], a["beta_p_stderr"]), (b["beta_p"], b["beta_p_stderr"])
    d = (pb - pa, math.hypot(sa, sb))
    k = n_big / n_small - 1
    limit = (pa - d[0] / k, math.hypot((1 + 1 / k) * sa, sb / k))
    side = "above" if d[0] >= 0 else "below"
    return (
        f"- Finite size at 0.698: {n_small} discs minus {n_big} give {fmt(*d, 4)} ({d[0] / d[1]:+.1f} SE); "
        f"as a `1/N` shift, {n_big} discs sit {fmt(abs(d[0]) / k, d[1] / k, 4)} {side} the large-`N` value, "
        f"{fmt(*limit, 4)} ({z_diff(limit, ENGEL_0698):+.1f} SE from Engel's)."
    )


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
        if p is None or name in EOS_FINITE:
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
