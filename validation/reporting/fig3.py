"""Fig. 3: `J_a/J_o` against the obstacle's height for the six driving
strengths, with clogged and over-dispersed points shown apart."""

from __future__ import annotations

import math

from .curve import ALPHA, HEIGHT, Curve, has_local_peak
from .folders import Study, claim_rows, pending, study
from .stats import DISPERSED, Z_MANY, Z_ONE, clogged_line, clogged_list, dispersed_line, dispersed_list, fmt, line, mark, mean_se, z_diff, z_prop

FIG3 = "fig3-driving-strength"
# the three weakest driving strengths at the paper's 45 replicas a point
FIG3_WEAK = "fig3-weak-driving"


def curves_by(s: Study, key: str) -> list[Curve]:
    """The study's points as one curve per value of the swept `key`, each
    with its reference."""
    refs = s.summary["references"]
    by: dict[float, list[dict]] = {}
    for p in s.summary["points"]:
        by.setdefault(p["params"][key], []).append(p)
    return [Curve(a, pts, refs[pts[0]["reference"]]) for a, pts in sorted(by.items())]


def fig3_curves(s: Study) -> list[Curve]:
    return curves_by(s, ALPHA)


def ratio_table(curves: list[Curve], label=lambda c: f"α = {c.alpha}", jo: str = "`J_o`", digits: int = 3) -> str:
    """`J_a/J_o` by height, a column a curve (clogged and unusable points
    marked), and each curve's `J_o` in the last row."""
    heights = [p["params"][HEIGHT] for p in curves[0].points]
    head = "| H/d | " + " | ".join(label(c) for c in curves) + " |"
    rows = [head, "|---|" + "---|" * len(curves)]
    for i, h in enumerate(heights):
        cells = []
        for c in curves:
            p = c.points[i]
            clog = f" ({p['clogged']}/{p['runs']} clogged)" if p["clogged"] else ""
            if p not in c.usable():
                cells.append(f"—{clog}")
            else:
                cells.append(fmt(*mean_se(p, "normalized"), digits=digits) + mark(p) + clog)
        rows.append(f"| {h:g} | " + " | ".join(cells) + " |")
    rows.append(f"| {jo} | " + " | ".join(fmt(*mean_se(c.reference, "flow_rate"), digits=5) for c in curves) + " |")
    return "\n".join(rows)


def fig3_table(curves: list[Curve]) -> str:
    return ratio_table(curves)


def fig3_peaks(curves: list[Curve]) -> str:
    rows = [
        "| α | peak H/d (12.5–15) | peak `J_a/J_o` | peak − 1 (SE) | largest later fall of `J_a` (SE) | clogged replicas |",
        "|---|---|---|---|---|---|",
    ]
    for c in curves:
        pk = c.peak()
        clogged, runs = c.clogged()
        if pk is None:
            rows.append(f"| {c.alpha} | — | — | — | — | {clogged}/{runs} |")
            continue
        r = mean_se(pk, "normalized")
        drop = c.largest_drop(after=pk["params"][HEIGHT])
        fall = f"{drop[0]:.1f} ({drop[1]['params'][HEIGHT]:g} → {drop[2]['params'][HEIGHT]:g})" if drop else "—"
        rows.append(
            f"| {c.alpha} | {pk['params'][HEIGHT]:g} | {fmt(*r)} | {(r[0] - 1) / r[1]:+.1f} | {fall} | {clogged}/{runs} |"
        )
    return "\n".join(rows)


def fig3_verdicts(curves: list[Curve]) -> list[tuple[str, str, str]]:
    """(the paper's claim, discflow's number, verdict) for Fig. 3's
    sentences that `curves` (all six α, or some) can test."""
    by = {c.alpha: c for c in curves}
    out = []

    def peak_value(c):
        return mean_se(c.peak(), "normalized")

    for alphas, claim, want in [
        ((0.062, 0.083), "mild local peak **below** 1 near H/d = 13.5", "below"),
        ((0.128, 0.222), "local peak **above** 1", "above"),
    ]:
        for a in alphas:
            c = by.get(a)
            if c is None or c.peak() is None:
                continue
            r = peak_value(c)
            z = (r[0] - 1) / r[1]
            local = has_local_peak(c)
            side = "below" if z < -Z_ONE else "above" if z > Z_ONE else "at"
            number = f"max {fmt(*r)} at {c.peak()['params'][HEIGHT]:g} ({z:+.1f} SE from 1); " + (
                "falls after it" if local else "no significant fall after it"
            )
            if not local:
                verdict = f"no peak resolved at these errors (±{100 * r[1]:.1f}%)"
            elif side == want:
                verdict = "reproduced"
            else:
                verdict = f"a peak, at 1 within 2 SE (not {want} it)" if side == "at" else "not reproduced"
            out.append((f"α = {a}: {claim}", number, verdict))
    c333, others = by.get(0.333), [by[a] for a in (0.128, 0.222) if a in by]
    if c333 is not None and c333.peak() is not None and others:
        zs = [z_diff(peak_value(c333), peak_value(o)) for o in others]
        number = f"peak {fmt(*peak_value(c333))}; against 0.128, 0.222: " + ", ".join(f"{z:+.1f} SE" for z in zs)
        lower = [o.alpha for o, z in zip(others, zs) if z < -Z_ONE]
        if not has_local_peak(c333) or not lower:
            verdict = "not reproduced"
        elif len(lower) == len(others):
            verdict = "reproduced"
        else:
            verdict = "lower than at " + ", ".join(f"{a}" for a in lower) + " only"
        out.append(("α = 0.333: peak slightly lower than at 0.128 and 0.222", number, verdict))
    c439 = by.get(0.439)
    if c439 is not None:
        drop = c439.largest_drop()
        number = f"largest fall anywhere {drop[0]:.1f} SE" if drop else "—"
        ok = drop is None or drop[0] < Z_MANY
        out.append(("α = 0.439: no peak, `J_a/J_o` increasing in H/d", number, "reproduced" if ok else "not reproduced"))
    if len(curves) >= 2:
        lo, hi = curves[0], curves[-1]
        (cl, nl), (ch, nh) = lo.clogged(), hi.clogged()
        out.append(
            (
                "clogging is worse at weaker driving",
                f"clogged replicas {cl}/{nl} at α = {lo.alpha}, {ch}/{nh} at α = {hi.alpha}",
                "not testable: no replica clogged at these heights"
                if cl == ch == 0
                else "reproduced"
                if cl / nl > ch / nh and z_prop(cl, nl, ch, nh) > Z_ONE
                else "not reproduced",
            )
        )
    return out


def bimodal_list(curves: list[Curve]) -> str:
    lines = [
        dispersed_line(f"α = {c.alpha}, H/d = {p['params'][HEIGHT]:g}", p, c.reference["flow_rate"]["mean"])
        for c in curves
        for p in c.usable()
    ]
    return dispersed_list(lines, "`J_a/J_o`")


def clog_effect(curves: list[Curve]) -> str:
    """For each point where some replicas clogged: the mean of the ones that
    flowed (reported) against the mean of all (what keeping them would give)."""
    lines = [
        clogged_line(f"α = {c.alpha}, H/d = {p['params'][HEIGHT]:g}", p, c.reference["flow_rate"]["mean"])
        for c in curves
        for p in c.points
    ]
    return clogged_list(lines, "`J_a/J_o`")


def clog_window(s: Study, curves: list[Curve]) -> str:
    """The clog rule's stretch of cycles in each α's own time: the discs
    that leave the hopper without an obstacle in that many cycles."""
    window = s.clog_time()
    if window is None:
        return f"`{s.name}/scenario.toml` names no clog time."
    rows = [
        f"| α | `J_o` (discs per cycle) | cycles per disc out | {window:,.0f} cycles, in discs out |",
        "|---|---|---|---|",
    ]
    for c in curves:
        jo = c.reference["flow_rate"]["mean"]
        rows.append(f"| {c.alpha} | {jo:.5f} | {1 / jo:.0f} | {window * jo:.0f} |" if jo else f"| {c.alpha} | 0 | — | — |")
    text = "The clog rule in each driving strength's own time (without an obstacle):\n\n" + "\n".join(rows)
    slope = power_law(curves)
    if slope is not None:
        text += f"\n\n`J_o` grows as α^{slope:.2f} across these α (least squares on log `J_o` against log α)."
    return text


def power_law(curves: list[Curve]) -> float | None:
    """The exponent k of J_o ∝ α^k, fitted on log-log axes."""
    pts = [(math.log(c.alpha), math.log(c.reference["flow_rate"]["mean"])) for c in curves if c.alpha > 0 and c.reference["flow_rate"]["mean"]]
    if len(pts) < 2:
        return None
    fit = line([x for x, _ in pts], [y for _, y in pts])
    return fit[0] if fit else None


def block_fig3() -> str:
    s = study(FIG3)
    if s is None:
        return pending(FIG3)
    curves = fig3_curves(s)
    return "\n\n".join(
        [
            s.provenance(),
            fig3_table(curves),
            "—: most replicas clogged (their mean would be biased towards the replicas "
            "that flowed; not used below). ‡: the replicas' egress counts are "
            f"over-dispersed (variance over mean > {DISPERSED:g}), listed below.",
            fig3_peaks(curves),
            clog_effect(curves),
            clog_window(s, curves),
            bimodal_list(curves),
        ]
    )


def block_fig3_weak() -> str:
    s = study(FIG3_WEAK)
    if s is None:
        return pending(FIG3_WEAK)
    curves = fig3_curves(s)
    return "\n\n".join([s.provenance(), fig3_table(curves), fig3_peaks(curves), clog_effect(curves), bimodal_list(curves)])


def replicas_a_point(s: Study) -> int:
    return min(p["runs"] for p in s.summary["points"])


def claims() -> list[str]:
    rows = claim_rows(
        FIG3,
        "Fig. 3: the six driving strengths",
        lambda s: [(f"Fig. 3, {claim}", number, verdict) for claim, number, verdict in fig3_verdicts(fig3_curves(s))],
    )
    return rows + claim_rows(
        FIG3_WEAK,
        "Fig. 3, α = 0.062, 0.083, 0.128 at the paper's 45 replicas a point",
        lambda s: [
            (f"Fig. 3, {claim} ({replicas_a_point(s)} replicas)", number, verdict)
            for claim, number, verdict in fig3_verdicts(fig3_curves(s))
        ],
    )


BLOCKS = {"fig3": block_fig3, "fig3-weak": block_fig3_weak}
