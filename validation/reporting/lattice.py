"""The lattice models: the lattice Tetris model with the obstacle at five
driving strengths, the void model against the kinematic model, and the
discharge of both against the orifice width."""

from __future__ import annotations

import math

from .curve import HEIGHT, Curve, local_peak
from .fig3 import curves_by, ratio_table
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
    return curves_by(s, SIDE)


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
    table = ratio_table(curves, label=lambda c: f"side = {c.alpha:g}", jo="`J_o` (per cycle)", digits=4)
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
            f"| {c.alpha:g} | {pk['params'][HEIGHT]:g} | {fmt(*r, digits=4)} | {(r[0] - 1) / r[1]:+.1f} | "
            f"{fall:.1f} ({pk['params'][HEIGHT]:g} → {to['params'][HEIGHT]:g}) | {clogged}/{runs} |"
        )
    clogs = clogged_list(
        [clogged_line(f"side = {c.alpha:g}, H/d = {p['params'][HEIGHT]:g}", p, mean_se(c.reference, "flow_rate")[0]) for c in curves for p in c.points],
        "J_a/J_o",
    )
    return "\n\n".join([table, "\n".join(peaks), clogs])


def above_one(p: dict) -> str:
    """Where a point's `J_a/J_o` lies against 1: above, below, or not
    told apart (at Z_ONE standard errors)."""
    r, se = mean_se(p, "normalized")
    z = (r - 1) / se if se > 0 else math.copysign(math.inf, r - 1)
    return "above 1" if z > Z_ONE else "below 1" if z < -Z_ONE else "not told apart from 1"


def obstacle_claims(s: Study) -> list[tuple[str, str, str]]:
    """Two claims: a local peak in the height (the rule of `local_peak`),
    and the paper's peak, `J_a` above `J_o` at some height."""
    curves = obstacle_curves(s)
    found = [(c.alpha, peak_of(c)) for c in curves]
    with_peak = [(side, f) for side, f in found if f is not None]
    number = "; ".join(
        f"side = {side:g}: H/d = {f[0]['params'][HEIGHT]:g}, J_a/J_o = {fmt(*mean_se(f[0], 'normalized'), digits=4)} ({above_one(f[0])}), then falls {f[1]:.1f} SE"
        for side, f in with_peak
    ) or f"no curve falls by {Z_MANY:g} SE after any height"
    verdict = f"holds at side = {', '.join(f'{side:g}' for side, _ in with_peak)}" if with_peak else "does not hold at any of the five drivings"
    highest = []
    for c in curves:
        top = max(c.usable(), key=lambda p: mean_se(p, "normalized")[0])
        r, se = mean_se(top, "normalized")
        highest.append((c.alpha, top, (r - 1) / se if se > 0 else math.inf))
    over = [(side, p) for side, p, z in highest if z > Z_MANY]
    numbers = "; ".join(f"side = {side:g}: {fmt(*mean_se(p, 'normalized'), digits=4)} at H/d = {p['params'][HEIGHT]:g}" for side, p, _ in highest)
    over_verdict = f"holds at side = {', '.join(f'{side:g}' for side, _ in over)}" if over else "does not hold at any of the five drivings"
    return [
        ("(our check) the lattice Tetris model has a local peak of `J_a/J_o` in the obstacle's height", number, verdict),
        (
            f"(our check) the lattice Tetris model's `J_a/J_o` exceeds 1 at some height (the highest point, by more than {Z_MANY:g} SE)",
            "highest: " + numbers,
            over_verdict,
        ),
    ]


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
    return claim_rows(OBSTACLE, "(our check) lattice Tetris: local peak with the obstacle", obstacle_claims) + claim_rows(
        VOID, "(our check) void model: b = a/(4√3)", lambda s: [void_claim(s)]
    )


BLOCKS = {
    OBSTACLE: lambda: block_of(OBSTACLE, obstacle_table),
    VOID: lambda: block_of(VOID, void_table),
}
