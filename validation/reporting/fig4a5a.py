"""Figs. 4a and 5a: `J_a/J_o` and `J_i/J_o` (the flow through the cut above
the obstacle) at α = 0.333 and 0.439."""

from __future__ import annotations

from .curve import HEIGHT, Curve, companion, crossing, has_local_peak
from .folders import Study, block_of, claim_rows
from .stats import Z_MANY, Z_ONE, fmt, mean_se

FIG4A, FIG5A = "fig4a-alpha333", "fig5a-alpha439"


def ji_table(s: Study) -> str:
    rows = ["| H/d | `J_a/J_o` | clogged | `J_i/J_o` | clogged |", "|---|---|---|---|---|"]
    for p in sorted(s.summary["points"], key=lambda p: p["params"][HEIGHT]):
        c = companion(p)
        a = fmt(*mean_se(p, "normalized")) if p["runs"] - p["clogged"] > p["runs"] / 2 else "—"
        i = fmt(*mean_se(c, "normalized")) if c and c["runs"] - c["clogged"] > c["runs"] / 2 else "—"
        rows.append(
            f"| {p['params'][HEIGHT]:g} | {a} | {p['clogged']}/{p['runs']} | {i} | "
            f"{c['clogged'] if c else 0}/{c['runs'] if c else 0} |"
        )
    ref = s.summary["references"][0]
    return "\n".join(rows) + f"\n\n`J_o = {fmt(*mean_se(ref, 'flow_rate'), digits=5)}` per cycle."


def ji_verdicts(s: Study, alpha: float) -> list[tuple[str, str, str]]:
    curve = Curve(alpha, s.summary["points"], s.summary["references"][0])
    out = []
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
