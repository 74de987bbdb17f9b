"""Figs. 4a and 5a: `J_a/J_o` and `J_i/J_o` (the flow through the cut above
the obstacle) at α = 0.333 and 0.439."""

from __future__ import annotations

from .curve import HEIGHT, Curve, companion, crossing, has_local_peak
from .folders import Study, block_of, claim_rows
from .stats import Z_MANY, Z_ONE, clogged_line, clogged_list, dispersed_line, dispersed_list, fmt, line, mark, mean_se, most_clogged

FIG4A, FIG5A = "fig4a-alpha333", "fig5a-alpha439"


def ji_table(s: Study) -> str:
    ref = s.summary["references"][0]
    jo = ref["flow_rate"]["mean"]
    rows = ["| H/d | `J_a/J_o` | clogged | `J_i/J_o` | clogged |", "|---|---|---|---|---|"]
    spread: list[str | None] = []
    clogs: list[str | None] = []
    for p in sorted(s.summary["points"], key=lambda p: p["params"][HEIGHT]):
        h = p["params"][HEIGHT]
        c = companion(p)
        a = "—" if most_clogged(p) else fmt(*mean_se(p, "normalized")) + mark(p)
        i = "—" if c is None or most_clogged(c) else fmt(*mean_se(c, "normalized")) + mark(c)
        rows.append(f"| {h:g} | {a} | {p['clogged']}/{p['runs']} | {i} | {c['clogged'] if c else 0}/{c['runs'] if c else 0} |")
        if a != "—":
            spread.append(dispersed_line(f"`J_a/J_o`, H/d = {h:g}", p, jo))
        if i != "—":
            spread.append(dispersed_line(f"`J_i/J_o`, H/d = {h:g}", c, jo))
        clogs.append(clogged_line(f"`J_a/J_o`, H/d = {h:g}", p, jo))
        if c is not None and "replicas" in c:
            clogs.append(clogged_line(f"`J_i/J_o`, H/d = {h:g}", c, jo))
    return "\n\n".join(
        [
            "\n".join(rows),
            f"`J_o = {fmt(*mean_se(ref, 'flow_rate'), digits=5)}` per cycle.",
            clogged_list(clogs, "the flow over `J_o`"),
            dispersed_list(spread, "flow over `J_o`"),
        ]
    )


LINEAR_FROM = 12.0  # J_i is fitted with a line from this height on (above the clogging range)
LINEAR_TO = 0.01  # and called linear when no point is further than this from the line


def ji_line(s: Study) -> tuple[float, float, float] | None:
    """J_i against H from LINEAR_FROM on, fitted with a straight line
    weighted by the errors: (slope per d, the largest residual as a
    fraction of J_i, the same in standard errors)."""
    pts = []
    for p in s.summary["points"]:
        c = companion(p)
        if c and p["params"][HEIGHT] >= LINEAR_FROM:
            j, se = mean_se(c, "flow_rate")
            if se > 0:
                pts.append((p["params"][HEIGHT], j, se))
    if len(pts) < 3:
        return None
    fit = line([h for h, _, _ in pts], [j for _, j, _ in pts], [1 / se**2 for _, _, se in pts])
    if fit is None:
        return None
    slope, intercept = fit
    worst = max(pts, key=lambda q: abs(q[1] - slope * q[0] - intercept) / q[1])
    off = abs(worst[1] - slope * worst[0] - intercept)
    return slope, off / worst[1], off / worst[2]


def ji_verdicts(s: Study, alpha: float) -> list[tuple[str, str, str]]:
    curve = Curve(alpha, s.summary["points"], s.summary["references"][0])
    out = []
    line = ji_line(s)
    if line is not None:
        slope, frac, z = line
        out.append(
            (
                f"α = {alpha}: `J_i` grows linearly with H/d",
                f"a line from H/d = {LINEAR_FROM:g}: slope {slope:.5f} per d, largest residual {100 * frac:.2f}% ({z:.1f} SE)"
                + (f"; within {100 * LINEAR_TO:g}% of a line, not within its errors" if z >= Z_MANY and frac < LINEAR_TO else ""),
                "reproduced" if frac < LINEAR_TO or z < Z_MANY else "not reproduced",
            )
        )
    cross = crossing(curve.points)
    if alpha == 0.333:
        if cross is None:
            out.append(("α = 0.333: `J_i/J_o` crosses 1 near H/d = 11.1", "no crossing", "not reproduced"))
        else:
            h, dh = cross
            ok = abs(h - 11.1) < max(Z_ONE * dh, 0.25)
            out.append(
                (
                    "α = 0.333: `J_i/J_o` crosses 1 near H/d = 11.1",
                    f"{h:.2f} ± {dh:.2f} (linear between the bracketing heights)",
                    "reproduced" if ok else "not reproduced",
                )
            )
        pk = curve.peak()
        if pk is not None:
            r = mean_se(pk, "normalized")
            h = pk["params"][HEIGHT]
            local = has_local_peak(curve)
            ok = local and 13.0 <= h <= 14.0 and (r[0] - 1) / r[1] > Z_ONE
            out.append(
                (
                    "α = 0.333: `J_a/J_o` peaks slightly above 1 near H/d = 13.6",
                    f"max {fmt(*r)} at {h:g}; " + ("falls after it" if local else "no significant fall after it"),
                    "reproduced" if ok else "not reproduced",
                )
            )
            c = companion(pk)
            if c is not None:
                ri = mean_se(c, "normalized")
                z = (ri[0] - 1) / ri[1]
                out.append(
                    (
                        "α = 0.333: the `J_a` peak lies where `J_i/J_o` > 1",
                        f"`J_i/J_o` = {fmt(*ri)} at the peak ({z:+.1f} SE from 1)",
                        "reproduced" if z > Z_ONE else "not reproduced",
                    )
                )
    else:
        drop = curve.largest_drop()
        out.append(
            (
                f"α = {alpha}: no peak (Fig. 5a)",
                f"largest fall anywhere {drop[0]:.1f} SE" if drop else "—",
                "reproduced" if drop is None or drop[0] < Z_MANY else "not reproduced",
            )
        )
    return out


def claims() -> list[str]:
    rows = []
    for name, fig, alpha in ((FIG4A, "4a", 0.333), (FIG5A, "5a", 0.439)):
        rows += claim_rows(name, f"Fig. {fig} (α = {alpha}): `J_a/J_o` and `J_i/J_o`", lambda s, a=alpha: ji_verdicts(s, a))
    return rows


BLOCKS = {
    "fig4a": lambda: block_of(FIG4A, ji_table),
    "fig5a": lambda: block_of(FIG5A, ji_table),
}
