"""Figs. 4b, 5b and 6: the CCDFs of the intervals between egress events and
of the runs of failed moves, at the heights the paper letters A to H."""

from __future__ import annotations

import math

from .curve import HEIGHT
from .folders import Study, block_of, claim_rows, study
from .stats import Z_MANY, Z_ONE, z_diff

FIG4B, FIG5B = "fig4b-ccdf-alpha333", "fig5b-ccdf-alpha439"
TAUS = (50, 100)  # cycles: a few mean egress intervals (about 20 at these α)
NU = 10  # failed moves in a row, for P(|n_hit| >= ν)


def tail_at(result: dict, x: int) -> tuple[float, float]:
    """P(X >= x) of a pooled CCDF and its standard error, read off its 95%
    band (the upper edge, which is not clamped at 0)."""
    xs, ps, up = result["ccdf"]["x"], result["ccdf"]["p"], result["band"]["upper"]
    k = next((i for i, v in enumerate(xs) if v >= x), None)
    if k is None:
        return 0.0, 0.0
    return ps[k], (up[k] - ps[k]) / 1.96


def heights_lettered(s: Study) -> list[tuple[str, dict]]:
    points = sorted(s.summary["points"], key=lambda p: p["params"][HEIGHT])
    return [(chr(ord("A") + k), p) for k, p in enumerate(points)]


def ccdf_table(s: Study) -> str:
    head = "| | " + " | ".join(f"{l} ({p['params'][HEIGHT]:g})" for l, p in heights_lettered(s)) + " |"
    rows = [head, "|---|" + "---|" * len(heights_lettered(s))]
    for tau in TAUS:
        cells = []
        for _, p in heights_lettered(s):
            o = p.get("observers", {}).get("EgressIntervals")
            cells.append("—" if o is None or not o["ccdf"]["x"] else "{:.2e} ± {:.1e}".format(*tail_at(o, tau)))
        rows.append(f"| P(Δt ≥ {tau}) | " + " | ".join(cells) + " |")
    cells = []
    for _, p in heights_lettered(s):
        o = p.get("observers", {}).get("HitStatistics")
        cells.append("—" if o is None or not o["ccdf"]["x"] else "{:.2e} ± {:.1e}".format(*tail_at(o, NU)))
    rows.append(f"| P(\\|n_hit\\| ≥ {NU}) | " + " | ".join(cells) + " |")
    clogged = ", ".join(f"{l}: {p['clogged']}/{p['runs']}" for l, p in heights_lettered(s) if p["clogged"])
    events = sum(p.get("observers", {}).get("EgressIntervals", {}).get("events", 0) for p in s.summary["points"])
    if s.clog_time() == math.inf:
        rule = "The clog rule is off in these runs (`clog_time = inf`): the long intervals of a clog are part of a replica's distribution."
    elif clogged:
        rule = f"Replicas that clogged (left out): {clogged}."
    else:
        rule = "No replica clogged."
    note = f"{events} egress events in all. {rule}"
    return "\n".join(rows) + "\n\n" + note


def ccdf_tails(s: Study, tau: int) -> dict[str, tuple[float, float]]:
    return {
        l: tail_at(p["observers"]["EgressIntervals"], tau)
        for l, p in heights_lettered(s)
        if p.get("observers", {}).get("EgressIntervals", {}).get("ccdf", {}).get("x")
    }


def missing(s: Study, letters: str, t: dict) -> str:
    """Why the letters without a CCDF have none (every replica clogged, or
    no egress), for a verdict's number; empty when none is missing."""
    why = []
    for l, p in heights_lettered(s):
        if l in letters and l not in t:
            why.append(f"{l}: {p['clogged']}/{p['runs']} clogged" if p["clogged"] else f"{l}: no egress")
    return f" ({'; '.join(why)}, left out)" if why else ""


def ccdf_verdicts(s: Study, alpha: float) -> list[tuple[str, str, str]]:
    """The paper's three ranges, each tested on the tails at every τ of
    TAUS (the paper does not say where its curves were read) and on the
    letters that have a CCDF: at least two along A–B–C, C and one of D–E,
    two of E–H. Where the τ disagree the verdict says at which it holds."""
    per_tau = [range_verdicts(s, alpha, tau) for tau in TAUS]
    out = []
    for k, (claim, _, _) in enumerate(per_tau[0]):
        numbers = "; ".join(f"τ = {tau}: {v[k][1]}" for tau, v in zip(TAUS, per_tau))
        verdicts = [v[k][2] for v in per_tau]
        if len(set(verdicts)) == 1:
            verdict = verdicts[0]
        else:
            held = [str(t) for t, v in zip(TAUS, verdicts) if v == "reproduced"]
            verdict = f"holds at τ = {', '.join(held)} only" if held else " / ".join(verdicts)
        out.append((claim, numbers + missing(s, "ABCDEFGH", ccdf_tails(s, TAUS[0])), verdict))
    return out


def range_verdicts(s: Study, alpha: float, tau: int) -> list[tuple[str, str, str]]:
    t = ccdf_tails(s, tau)
    out = []
    abc = [l for l in "ABC" if l in t]
    claim = f"α = {alpha}: P(Δt ≥ τ) falls along A–B–C"
    if len(abc) < 2:
        out.append((claim, "fewer than two of A, B, C have a CCDF", "not testable"))
    else:
        steps = list(zip(abc, abc[1:]))
        falls = [z_diff(t[a], t[b]) for a, b in steps]
        number = ", ".join(f"{a}→{b} {-z:+.1f} SE" for (a, b), z in zip(steps, falls))
        out.append((claim, number, "reproduced" if all(z > Z_ONE for z in falls) else "not reproduced"))
    de = [x for x in "DE" if x in t]
    rise_claim = (
        "α = 0.333: P(Δt ≥ τ) rises along C–D–E (clogging)"
        if alpha == 0.333
        else f"α = {alpha}: no such rise after C; P(Δt ≥ τ) falls to a steady value"
    )
    if "C" not in t or not de:
        out.append((rise_claim, "C, or both D and E, have no CCDF", "not testable"))
    else:
        rise = max(z_diff(t[x], t["C"]) for x in de)
        held = rise > Z_ONE if alpha == 0.333 else rise < Z_ONE
        out.append((rise_claim, f"largest rise from C, at D or E, {rise:+.1f} SE", "reproduced" if held else "not reproduced"))
    far = [k for k in "EFGH" if k in t]
    spread = max((abs(z_diff(t[a], t[b])) for i, a in enumerate(far) for b in far[i + 1 :]), default=0.0)
    out.append(
        (
            f"α = {alpha}: no clear trend along E–F–G–H",
            f"largest difference of two, {spread:.1f} SE",
            ("reproduced" if spread < Z_MANY else "not reproduced") if len(far) >= 2 else "not testable",
        )
    )
    return out


def hit_spread(s: Study) -> tuple[float, float] | None:
    """ln(max/min) over the heights of P(|n_hit| >= NU), with its error."""
    vals = []
    for _, p in heights_lettered(s):
        o = p.get("observers", {}).get("HitStatistics")
        if o and o["ccdf"]["x"]:
            v, se = tail_at(o, NU)
            if v > 0:
                vals.append((v, se))
    if len(vals) < 2:
        return None
    hi, lo = max(vals), min(vals)
    return math.log(hi[0] / lo[0]), math.hypot(hi[1] / hi[0], lo[1] / lo[0])


def hit_verdict(a: Study, b: Study) -> tuple[str, str, str] | None:
    sa, sb = hit_spread(a), hit_spread(b)
    if sa is None or sb is None:
        return None
    z = z_diff(sa, sb)
    return (
        "Fig. 6: P(\\|n_hit\\| ≥ ν) varies more across the heights at α = 0.333 than at 0.439",
        f"ln(max/min) at ν = {NU}: {sa[0]:.2f} ± {sa[1]:.2f} against {sb[0]:.2f} ± {sb[1]:.2f} ({z:+.1f} SE)",
        "reproduced" if z > Z_ONE else "not reproduced",
    )


def claims() -> list[str]:
    rows = []
    for name, fig, alpha in ((FIG4B, "4b", 0.333), (FIG5B, "5b", 0.439)):
        rows += claim_rows(name, f"Fig. {fig} (α = {alpha}): the CCDF of egress intervals", lambda s, a=alpha: ccdf_verdicts(s, a))
    a, b = study(FIG4B), study(FIG5B)
    v = hit_verdict(a, b) if a and b else None
    if v:
        rows.append(f"| {v[0]} | {v[1]} | {v[2]} | `{FIG4B}/`, `{FIG5B}/` |")
    return rows


BLOCKS = {
    "fig4b": lambda: block_of(FIG4B, ccdf_table),
    "fig5b": lambda: block_of(FIG5B, ccdf_table),
}
