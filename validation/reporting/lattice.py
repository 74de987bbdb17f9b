"""The lattice models: the lattice Tetris model with the obstacle at five
driving strengths, the void model against the kinematic model, and the
discharge of both against the orifice width."""

from __future__ import annotations

import math

from .curve import HEIGHT, Curve, local_peak
from .folders import Study, block_of, claim_rows
from .stats import Z_MANY, Z_ONE, clogged_line, clogged_list, fmt, mean_se, z_diff

OBSTACLE = "lattice-tetris-obstacle"
VOID = "void-kinematic"
SIDE = "model.side"
RELEASE = "model.release"
# the kinematic model's spreading length for dilute voids on the
# triangular lattice of spacing 1: each row (height √3/2) a step of ±1/2
B_VOID = 1 / (4 * math.sqrt(3))
# the heights searched for a local peak: the whole sweep but its ends
PEAK_WINDOW = (9.0, 23.0)


# ---------------------------------------------------------------- obstacle


def obstacle_curves(s: Study) -> list[Curve]:
    refs = s.summary["references"]
    by_side: dict[float, list[dict]] = {}
    for p in s.summary["points"]:
        by_side.setdefault(p["params"][SIDE], []).append(p)
    return [Curve(side, pts, refs[pts[0]["reference"]]) for side, pts in sorted(by_side.items())]


def peak_of(c: Curve) -> tuple[dict, float, dict] | None:
    """The local peak (the highest point after which J_a falls by more
    than Z_MANY standard errors to a higher height), the largest such fall
    and the point it falls to; None without one."""
    pk = local_peak(c, *PEAK_WINDOW)
    if pk is None:
        return None
    h = pk["params"][HEIGHT]
    later = [p for p in c.usable() if p["params"][HEIGHT] > h]
    fall, to = max(((z_diff(mean_se(pk, "flow_rate"), mean_se(p, "flow_rate")), p) for p in later), key=lambda t: t[0])
    return pk, fall, to


def obstacle_table(s: Study) -> str:
    curves = obstacle_curves(s)
    heights = [p["params"][HEIGHT] for p in curves[0].points]
    head = "| H/d | " + " | ".join(f"side = {c.alpha:g}" for c in curves) + " |"
    rows = [head, "|---|" + "---|" * len(curves)]
    for i, h in enumerate(heights):
        cells = []
        for c in curves:
            p = c.points[i]
            clog = f" ({p['clogged']}/{p['runs']} clogged)" if p["clogged"] else ""
            cells.append((fmt(*mean_se(p, "normalized")) if p in c.usable() else "—") + clog)
        rows.append(f"| {h:g} | " + " | ".join(cells) + " |")
    rows.append("| `J_o` (per cycle) | " + " | ".join(fmt(*mean_se(c.reference, "flow_rate"), digits=5) for c in curves) + " |")
    peaks = [
        f"| side | local peak H/d ({PEAK_WINDOW[0]:g}–{PEAK_WINDOW[1]:g}) | `J_a/J_o` there | peak − 1 (SE) | largest later fall of `J_a` (SE) | clogged replicas |",
        "|---|---|---|---|---|---|",
    ]
    for c in curves:
        clogged, runs = c.clogged()
        found = peak_of(c)
        if found is None:
            peaks.append(f"| {c.alpha:g} | none | — | — | — | {clogged}/{runs} |")
            continue
        pk, fall, to = found
        r = mean_se(pk, "normalized")
        peaks.append(
            f"| {c.alpha:g} | {pk['params'][HEIGHT]:g} | {fmt(*r)} | {(r[0] - 1) / r[1]:+.1f} | "
            f"{fall:.1f} ({pk['params'][HEIGHT]:g} → {to['params'][HEIGHT]:g}) | {clogged}/{runs} |"
        )
    clogs = clogged_list(
        [clogged_line(f"side = {c.alpha:g}, H/d = {p['params'][HEIGHT]:g}", p, mean_se(c.reference, "flow_rate")[0]) for c in curves for p in c.points],
        "J_a/J_o",
    )
    return "\n\n".join(["\n".join(rows), "\n".join(peaks), clogs])


def obstacle_claim(s: Study) -> tuple[str, str, str]:
    found = [(c.alpha, peak_of(c)) for c in obstacle_curves(s)]
    with_peak = [(side, f) for side, f in found if f is not None]
    number = "; ".join(
        f"side = {side:g}: H/d = {f[0]['params'][HEIGHT]:g}, J_a/J_o = {fmt(*mean_se(f[0], 'normalized'))}, then falls {f[1]:.1f} SE"
        for side, f in with_peak
    ) or f"no curve falls by {Z_MANY:g} SE after any height"
    verdict = f"holds at side = {', '.join(f'{side:g}' for side, _ in with_peak)}" if with_peak else "does not hold at any of the five drivings"
    return ("(our check) the lattice Tetris model has a local peak of `J_a/J_o` in the obstacle's height", number, verdict)


# ---------------------------------------------------------------- void model


def void_fits(s: Study) -> list[tuple[dict, dict]]:
    """(point, its KinematicFit entry) by release."""
    fits = s.summary["analyses"]["KinematicFit"]["fits"]
    return sorted(((s.summary["points"][f["point"]], f) for f in fits), key=lambda t: t[0]["params"][RELEASE])


def void_table(s: Study) -> str:
    rows = [
        "| release | J (per step) | b (d) | b − a/(4√3) (SE) | σ₀² (d²) | line χ² / dof | rows' Gaussians χ² / dof |",
        "|---|---|---|---|---|---|---|",
    ]
    for p, f in void_fits(s):
        if "error" in f:
            rows.append(f"| {p['params'][RELEASE]:g} | {fmt(*mean_se(p, 'flow_rate'), digits=4)} | {f['error']} | | | | |")
            continue
        z = (f["b"] - B_VOID) / f["b_stderr"]
        rows.append(
            f"| {p['params'][RELEASE]:g} | {fmt(*mean_se(p, 'flow_rate'), digits=4)} | {fmt(f['b'], f['b_stderr'], 4)} | {z:+.1f} | "
            f"{fmt(f['sigma2_0'], f['sigma2_0_stderr'], 2)} | {f['chi2']:.1f} / {f['dof']} | {f['rows_chi2']:.0f} / {f['rows_dof']} |"
        )
    return f"The kinematic model's b for dilute voids: a/(4√3) = {B_VOID:.4f} d.\n\n" + "\n".join(rows)


def void_claim(s: Study) -> tuple[str, str, str]:
    p, f = void_fits(s)[0]
    if "error" in f:
        return ("(our check) void model, dilute voids: b = a/(4√3)", f["error"], "not testable")
    z = (f["b"] - B_VOID) / f["b_stderr"]
    verdict = "holds" if abs(z) < Z_ONE else "does not hold"
    return (
        "(our check) void model, dilute voids: the velocity profile spreads as the kinematic model says, b = a/(4√3)",
        f"release {p['params'][RELEASE]:g}: b = {fmt(f['b'], f['b_stderr'], 4)} d against {B_VOID:.4f} ({z:+.1f} SE)",
        verdict,
    )


def claims() -> list[str]:
    return claim_rows(OBSTACLE, "(our check) lattice Tetris: local peak with the obstacle", lambda s: [obstacle_claim(s)]) + claim_rows(
        VOID, "(our check) void model: b = a/(4√3)", lambda s: [void_claim(s)]
    )


BLOCKS = {
    OBSTACLE: lambda: block_of(OBSTACLE, obstacle_table),
    VOID: lambda: block_of(VOID, void_table),
}
