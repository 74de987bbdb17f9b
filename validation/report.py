#!/usr/bin/env python3
"""Regenerate VALIDATION.md's tables from the committed results in validation/.

VALIDATION.md holds generated blocks between two markers:

    <!-- report: NAME -->
    ...
    <!-- end report: NAME -->

Each NAME is a function below that reads the folders under validation/ and
returns the block's markdown. Prose outside the blocks is written by hand;
numbers inside them come only from data.

    python3 validation/report.py            show which blocks differ
    python3 validation/report.py --write    rewrite the blocks in place
    python3 validation/report.py --check    exit 1 if a block differs (CI)
    python3 validation/report.py --figures  also redraw each finished
                                            folder's figures (discflow plot;
                                            DISCFLOW names the binary)

A study's folder is finished when it holds summary.json (validation/campaign
copies it there at the end of a run). A block whose folder is not finished
says so, so the document never shows numbers that are not in the repository.

Standard library only: CI runs it with a bare python3.
"""

from __future__ import annotations

import difflib
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
VALIDATION = ROOT / "validation"
DOCUMENT = ROOT / "VALIDATION.md"

# A difference is called real at this many standard errors, when one
# comparison is made ...
Z_ONE = 2.0
# ... and at this many when it is the largest of many (a drop anywhere along
# a curve of 20 heights: about 190 pairs).
Z_MANY = 3.0


# ---------------------------------------------------------------- reading


class Study:
    """One finished folder: its summary and the provenance of its run."""

    def __init__(self, name: str):
        self.name = name
        folder = VALIDATION / name
        self.summary = json.loads((folder / "summary.json").read_text())
        self.run = json.loads((folder / "run.json").read_text())

    @property
    def commit(self) -> str:
        return self.run["provenance"]["commit"][:7]

    @property
    def date(self) -> str:
        return self.run["provenance"]["finished"][:10]

    def provenance(self) -> str:
        replicas = sum(len(p["replicas"]) for p in self.summary["points"])
        replicas += sum(len(r.get("replicas", [])) for r in self.summary.get("references", []))
        for p in self.summary["points"]:
            for c in p.get("companions", {}).values():
                replicas += len(c.get("replicas", []))
        threads = self.run["provenance"]["threads"]
        return (
            f"`validation/{self.name}/`: run on {self.date} at commit {self.commit}, "
            f"{replicas} replicas ({threads} thread{'s' if threads != 1 else ''})."
        )


def study(name: str) -> Study | None:
    return Study(name) if (VALIDATION / name / "summary.json").is_file() else None


def pending(name: str) -> str:
    args = VALIDATION / name / "args"
    how = f"`validation/campaign run {name}`" if args.is_file() else f"see `validation/{name}/`"
    return f"*Not run yet: `validation/{name}/` holds no results ({how}).*"


def block_of(name: str, table) -> str:
    """A block for one folder: its provenance and `table(study)`, or that it
    has not run."""
    s = study(name)
    return pending(name) if s is None else s.provenance() + "\n\n" + table(s)


# ---------------------------------------------------------------- numbers


def fmt(mean: float, se: float, digits: int = 3) -> str:
    if mean is None or math.isnan(mean):
        return "—"
    if se is None or math.isnan(se):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} ± {se:.{digits}f}"


def z_diff(a: tuple[float, float], b: tuple[float, float]) -> float:
    """(a − b) in standard errors, a and b independent (mean, se) pairs."""
    se = math.hypot(a[1], b[1])
    return (a[0] - b[0]) / se if se > 0 else math.copysign(math.inf, a[0] - b[0])


def mean_se(point: dict, key: str) -> tuple[float, float]:
    """(mean, standard error); NaN where the summary has null (no replica
    flowed, or one alone)."""
    v = point.get(key) or {}
    nan = float("nan")
    mean, se = v.get("mean"), v.get("stderr")
    return (nan if mean is None else mean), (nan if se is None else se)


def dispersion(point: dict) -> float:
    """Variance of the flowing replicas' egress counts over their mean.

    About 1 or less for a steady flow (egress is at most Poisson-like); far
    above it, the replicas flow at different rates: a bimodal point, whose
    standard error does not describe a Gaussian spread.
    """
    counts = [r["egress"] for r in point["replicas"] if not r["clogged"]]
    if len(counts) < 2:
        return math.nan
    m = sum(counts) / len(counts)
    var = sum((c - m) ** 2 for c in counts) / (len(counts) - 1)
    return var / m if m > 0 else math.nan


# ---------------------------------------------------------------- Fig. 3

FIG3 = "fig3-driving-strength"
HEIGHT = "boundaries.1.height"
ALPHA = "model.proposal.alpha"
DISPERSED = 4.0  # dispersion above which a point's replicas are listed


class Curve:
    """J_a/J_o against H at one α, with its clogged and bimodal points."""

    def __init__(self, alpha: float, points: list[dict], reference: dict):
        self.alpha = alpha
        self.points = sorted(points, key=lambda p: p["params"][HEIGHT])
        self.reference = reference

    def usable(self) -> list[dict]:
        """Points where most replicas flowed: the ones verdicts use."""
        return [p for p in self.points if p["runs"] - p["clogged"] > p["runs"] / 2]

    def peak(self, lo: float = 12.5, hi: float = 15.0) -> dict | None:
        """The largest `J_a/J_o` between heights `lo` and `hi`."""
        window = [p for p in self.usable() if lo <= p["params"][HEIGHT] <= hi]
        window = [p for p in window if not math.isnan(mean_se(p, "normalized")[0])]
        return max(window, key=lambda p: p["normalized"]["mean"]) if window else None

    def largest_drop(self, after: float = -math.inf) -> tuple[float, dict, dict] | None:
        """The largest fall of J_a from a height to a higher one, in standard
        errors of J_a alone (J_o is common to both and cancels)."""
        best = None
        pts = [p for p in self.usable() if p["params"][HEIGHT] >= after]
        for i, a in enumerate(pts):
            for b in pts[i + 1 :]:
                z = z_diff(mean_se(a, "flow_rate"), mean_se(b, "flow_rate"))
                if best is None or z > best[0]:
                    best = (z, a, b)
        return best

    def clogged(self) -> tuple[int, int]:
        return sum(p["clogged"] for p in self.points), sum(p["runs"] for p in self.points)


def fig3_curves(s: Study) -> list[Curve]:
    refs = s.summary["references"]
    by_alpha: dict[float, list[dict]] = {}
    for p in s.summary["points"]:
        by_alpha.setdefault(p["params"][ALPHA], []).append(p)
    return [Curve(a, pts, refs[pts[0]["reference"]]) for a, pts in sorted(by_alpha.items())]


def fig3_table(curves: list[Curve]) -> str:
    heights = [p["params"][HEIGHT] for p in curves[0].points]
    head = "| H/d | " + " | ".join(f"α = {c.alpha}" for c in curves) + " |"
    rows = [head, "|---|" + "---|" * len(curves)]
    for i, h in enumerate(heights):
        cells = []
        for c in curves:
            p = c.points[i]
            clog = f" ({p['clogged']}/{p['runs']} clogged)" if p["clogged"] else ""
            if p not in c.usable():
                cells.append(f"—{clog}")
            else:
                mark = " ‡" if dispersion(p) > DISPERSED else ""
                cells.append(fmt(*mean_se(p, "normalized")) + mark + clog)
        rows.append(f"| {h:g} | " + " | ".join(cells) + " |")
    jo = [fmt(*mean_se(c.reference, "flow_rate"), digits=5) for c in curves]
    rows.append("| `J_o` | " + " | ".join(jo) + " |")
    return "\n".join(rows)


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


def has_local_peak(c: Curve, lo: float = 12.5, hi: float = 15.0) -> bool:
    pk = c.peak(lo, hi)
    if pk is None:
        return False
    drop = c.largest_drop(after=pk["params"][HEIGHT])
    return drop is not None and drop[0] > Z_MANY


def fig3_verdicts(curves: list[Curve]) -> list[tuple[str, str, str]]:
    """(the paper's claim, discflow's number, verdict) for Fig. 3's sentences."""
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
            ok = local and side == want
            number = f"max {fmt(*r)} at {c.peak()['params'][HEIGHT]:g} ({z:+.1f} SE from 1); " + (
                "falls after it" if local else "no significant fall after it"
            )
            out.append((f"α = {a}: {claim}", number, "reproduced" if ok else "not reproduced"))
    c333, others = by.get(0.333), [by[a] for a in (0.128, 0.222) if a in by]
    if c333 is not None and c333.peak() is not None and others:
        zs = [z_diff(peak_value(c333), peak_value(o)) for o in others]
        number = f"peak {fmt(*peak_value(c333))}; against 0.128, 0.222: " + ", ".join(f"{z:+.1f} SE" for z in zs)
        ok = has_local_peak(c333) and all(z < -Z_ONE for z in zs)
        out.append(("α = 0.333: peak slightly lower than at 0.128 and 0.222", number, "reproduced" if ok else "not reproduced"))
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
                "reproduced" if cl / nl > ch / nh and z_prop(cl, nl, ch, nh) > Z_ONE else "not reproduced",
            )
        )
    return out


def z_prop(k1: int, n1: int, k2: int, n2: int) -> float:
    """Two-proportion z statistic for k1/n1 > k2/n2 (pooled)."""
    p = (k1 + k2) / (n1 + n2)
    se = math.sqrt(p * (1 - p) * (1 / n1 + 1 / n2))
    return (k1 / n1 - k2 / n2) / se if se > 0 else 0.0


def bimodal_list(curves: list[Curve]) -> str:
    lines = []
    for c in curves:
        for p in c.usable():
            d = dispersion(p)
            if d > DISPERSED:
                values = ", ".join(f"{r['flow_rate'] / c.reference['flow_rate']['mean']:.2f}" for r in p["replicas"] if not r["clogged"])
                lines.append(f"- α = {c.alpha}, H/d = {p['params'][HEIGHT]:g} (dispersion {d:.0f}): {values}")
    if not lines:
        return "No point's replicas are over-dispersed."
    return "Points marked ‡, each replica's `J_a/J_o` (the mean ± SE above does not describe these):\n\n" + "\n".join(lines)


def clog_effect(curves: list[Curve]) -> str:
    """For each point where some replicas clogged: the mean of the ones that
    flowed (reported) against the mean of all (what keeping them would give)."""
    lines = []
    for c in curves:
        jo = c.reference["flow_rate"]["mean"]
        for p in c.points:
            if not p["clogged"] or not jo:
                continue
            flowing = [r["flow_rate"] for r in p["replicas"] if not r["clogged"]]
            every = [r["flow_rate"] for r in p["replicas"]]
            kept = f"{sum(flowing) / len(flowing) / jo:.3f}" if flowing else "—"
            lines.append(
                f"- α = {c.alpha}, H/d = {p['params'][HEIGHT]:g}: {p['clogged']}/{p['runs']} clogged; "
                f"`J_a/J_o` {kept} without them, {sum(every) / len(every) / jo:.3f} with them"
                + ("" if p in c.usable() else " (not used: most clogged)")
            )
    if not lines:
        return "No replica clogged."
    return "Where replicas clogged, and what leaving them out does to the mean:\n\n" + "\n".join(lines)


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
            bimodal_list(curves),
        ]
    )


# ---------------------------------------------------------------- Figs. 4a, 5a

FIG4A, FIG5A = "fig4a-alpha333", "fig5a-alpha439"


def companion(p: dict) -> dict | None:
    return p.get("companions", {}).get("cut")


def crossing(points: list[dict]) -> tuple[float, float] | None:
    """Where J_i/J_o first reaches 1, by linear interpolation between the
    two heights that bracket it, with the error propagated from theirs."""
    pts = [(p["params"][HEIGHT], mean_se(companion(p), "normalized")) for p in points if companion(p)]
    for (h1, (r1, s1)), (h2, (r2, s2)) in zip(pts, pts[1:]):
        if r1 < 1 <= r2:
            t = (1 - r1) / (r2 - r1)
            # dH/dr1 = (H2 − H1)(r2 − 1)/(r2 − r1)², dH/dr2 = −(H2 − H1)(1 − r1)/(r2 − r1)²
            g1 = (h2 - h1) * (r2 - 1) / (r2 - r1) ** 2
            g2 = (h2 - h1) * (1 - r1) / (r2 - r1) ** 2
            return h1 + t * (h2 - h1), math.hypot(g1 * s1, g2 * s2)
    return None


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


# ---------------------------------------------------------------- Figs. 4b, 5b, 6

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
    note = f"{events} egress events in all. " + (f"Replicas that clogged (left out): {clogged}." if clogged else "No replica clogged.")
    return "\n".join(rows) + "\n\n" + note


def ccdf_tails(s: Study, tau: int) -> dict[str, tuple[float, float]]:
    return {
        l: tail_at(p["observers"]["EgressIntervals"], tau)
        for l, p in heights_lettered(s)
        if p.get("observers", {}).get("EgressIntervals", {}).get("ccdf", {}).get("x")
    }


def ccdf_verdicts(s: Study, alpha: float) -> list[tuple[str, str, str]]:
    t = ccdf_tails(s, 100)
    out = []
    if not all(k in t for k in "ABCDE"):
        return [(f"α = {alpha}: the CCDF ranges A–B–C, C–D–E, E–H", "heights missing or without egress", "not testable")]
    falls = [z_diff(t[a], t[b]) for a, b in (("A", "B"), ("B", "C"))]
    out.append(
        (
            f"α = {alpha}: P(Δt ≥ τ) falls along A–B–C",
            "P(Δt ≥ 100) changes A→B {:+.1f} SE, B→C {:+.1f} SE".format(*(-z for z in falls)),
            "reproduced" if all(z > Z_ONE for z in falls) else "not reproduced",
        )
    )
    rise = max(z_diff(t[x], t["C"]) for x in "DE")
    if alpha == 0.333:
        out.append(
            (
                "α = 0.333: P(Δt ≥ τ) rises along C–D–E (clogging)",
                f"largest rise from C, at D or E: {rise:+.1f} SE",
                "reproduced" if rise > Z_ONE else "not reproduced",
            )
        )
    else:
        out.append(
            (
                f"α = {alpha}: no such rise after C",
                f"largest rise from C, at D or E: {rise:+.1f} SE",
                "reproduced" if rise < Z_ONE else "not reproduced",
            )
        )
    far = [k for k in "EFGH" if k in t]
    spread = max((abs(z_diff(t[a], t[b])) for i, a in enumerate(far) for b in far[i + 1 :]), default=0.0)
    out.append(
        (
            f"α = {alpha}: no clear trend along E–F–G–H",
            f"largest difference between two of them: {spread:.1f} SE",
            "reproduced" if spread < Z_MANY else "not reproduced",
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


# ---------------------------------------------------------------- Figs. 1b, 2

FIG1B, FIG2 = "fig1b-snapshot", "fig2-arch-alpha1"
ORIFICE = "boundaries.0.orifice"


def clogging_of(p: dict) -> dict:
    return p["observers"]["Clogging"]


def fig2_table(s: Study) -> str:
    rows = [
        "| w/d | replicas | clogs | broken within the window | mean duration of a broken clog (cycles) | discs in the arch | arch span (d) |",
        "|---|---|---|---|---|---|---|",
    ]
    for p in sorted(s.summary["points"], key=lambda p: p["params"][ORIFICE]):
        c = clogging_of(p)
        d, a = c["clog_duration"], c["arch"]
        dur = f"{d['mean']:.0f} ± {d['stderr']:.0f}" if d["count"] > 1 else "—"
        size = fmt(a["size"]["mean"], a["size"]["stderr"] or 0.0, 2) if a["size"]["count"] else "—"
        span = fmt(a["span"]["mean"], a["span"]["stderr"] or 0.0, 2) if a["span"]["count"] else "—"
        rows.append(f"| {p['params'][ORIFICE]:g} | {p['runs']} | {c['clogs']} | {d['count']} | {dur} | {size} | {span} |")
    return "\n".join(rows)


def fig2_claim(s: Study) -> tuple[str, str, str]:
    clogs = sum(clogging_of(p)["clogs"] for p in s.summary["points"])
    broken = sum(clogging_of(p)["clog_duration"]["count"] for p in s.summary["points"])
    sizes = [(clogging_of(p)["arch"]["size"]["mean"], clogging_of(p)["arch"]["size"]["count"]) for p in s.summary["points"] if clogging_of(p)["arch"]["size"]["count"]]
    n = sum(c for _, c in sizes)
    mean = sum(m * c for m, c in sizes) / n if n else math.nan
    ok = clogs > 0 and broken > 0
    return (
        "Fig. 2 (α = 1.0): an arch of three discs forms and breaks by itself",
        f"{clogs} clogs, {broken} broke within the window; {mean:.2f} discs an arch on average",
        "reproduced" if ok else "not reproduced",
    )


# ---------------------------------------------------------------- MD (appendix)

MD_DT, MD_ROUND, MD_FLAT, MD_BI = "md-dt-independence", "md-mono-round", "md-mono-flat", "md-bidisperse-round"
MD_HYPOTHESES = [
    ("md-hyp-damping-reduced-mass", "damping on the reduced mass (LAMMPS `gran/hooke`)"),
    ("md-hyp-bidisperse-equal-mass", "equal masses in the mixture"),
    ("md-hyp-bidisperse-obstacle-small-units", "the mixture's obstacle 9.296 small diameters"),
]
D_LARGE = 1.4  # the mixture's heights are in small diameters; the paper's axis is H/d_l
MD_WINDOW = (8.0, 16.0)  # where the paper's MD peaks are (H/d 11 to 12)


def md_curve(s: Study) -> Curve:
    return Curve(0.0, s.summary["points"], s.summary["references"][0])


def md_table(s: Study, scale: float = 1.0) -> str:
    has_ji = any(companion(p) for p in s.summary["points"])
    head = "| H/d | `J_a` | `J_a/J_o` | clogged |" + (" `J_i/J_o` |" if has_ji else "")
    rows = [head, "|---|---|---|---|" + ("---|" if has_ji else "")]
    for p in sorted(s.summary["points"], key=lambda p: p["params"][HEIGHT]):
        line = (
            f"| {p['params'][HEIGHT] / scale:.4g} | {fmt(*mean_se(p, 'flow_rate'), digits=4)} | "
            f"{fmt(*mean_se(p, 'normalized'))} | {p['clogged']}/{p['runs']} |"
        )
        if has_ji:
            c = companion(p)
            line += f" {fmt(*mean_se(c, 'normalized')) if c else '—'} |"
        rows.append(line)
    ref = s.summary["references"][0]
    return "\n".join(rows) + f"\n\n`J_o = {fmt(*mean_se(ref, 'flow_rate'), digits=5)}` per time unit."


def md_dt_table(s: Study) -> str:
    pts = sorted(s.summary["points"], key=lambda p: p["params"]["model.dt"])
    rows = ["| `dt` | `J_o` (per time unit) | against the smallest `dt` (SE) |", "|---|---|---|"]
    for p in pts:
        z = z_diff(mean_se(p, "flow_rate"), mean_se(pts[0], "flow_rate"))
        rows.append(f"| {p['params']['model.dt']:g} | {fmt(*mean_se(p, 'flow_rate'), digits=5)} | {z:+.1f} |")
    return "\n".join(rows)


def span(where: tuple[float, float]) -> str:
    return f"{where[0]:g}" if where[0] == where[1] else f"{where[0]:g}–{where[1]:g}"


def md_peak_claims(name: str, what: str, scale: float, where: tuple[float, float]) -> list[tuple[str, str, str]]:
    s = study(name)
    if s is None:
        return [(f"MD, {what}: a local peak below 1 at H/d ≈ {span(where)}", "not run yet", "—")]
    c = md_curve(s)
    lo, hi = MD_WINDOW[0] * scale, MD_WINDOW[1] * scale
    pk = c.peak(lo, hi)
    if pk is None:
        return [(f"MD, {what}: a local peak", "no usable point", "not testable")]
    r, h = mean_se(pk, "normalized"), pk["params"][HEIGHT] / scale
    local = has_local_peak(c, lo, hi)
    below = (r[0] - 1) / r[1] < -Z_ONE
    place = where[0] - 0.5 <= h <= where[1] + 0.5
    return [
        (
            f"MD, {what}: a local peak below 1 at H/d ≈ {span(where)}",
            f"max {fmt(*r)} at {h:.3g}; " + ("falls after it" if local else "no significant fall after it"),
            "reproduced" if local and below and place else ("shape reproduced, place not" if local and below else "not reproduced"),
        )
    ]


def md_claims() -> list[tuple[str, str, str, str]]:
    out = []
    d = study(MD_DT)
    if d is not None:
        pts = sorted(d.summary["points"], key=lambda p: p["params"]["model.dt"])
        z = z_diff(mean_se(pts[-1], "flow_rate"), mean_se(pts[0], "flow_rate"))
        out.append(
            (
                f"(our check) MD `J_o` does not depend on `dt` up to {pts[-1]['params']['model.dt']:g}",
                f"`dt` = {pts[-1]['params']['model.dt']:g} against {pts[0]['params']['model.dt']:g}: {z:+.1f} SE",
                "holds" if abs(z) < Z_ONE else "does not hold",
                f"{MD_DT}/",
            )
        )
    for claim in md_peak_claims(MD_ROUND, "mono, round obstacle", 1.0, (12, 12)):
        out.append((*claim, MD_ROUND))
    for claim in md_peak_claims(MD_FLAT, "mono, flat obstacle", 1.0, (11, 12)):
        out.append((*claim, MD_FLAT))
    for claim in md_peak_claims(MD_BI, "bidisperse, round obstacle (H/d_l)", D_LARGE, (11.4, 11.4)):
        out.append((*claim, MD_BI))
    r, f = study(MD_ROUND), study(MD_FLAT)
    if r and f:
        # "blocks less": J_a/J_o higher at the heights both ran, compared point by point
        both = {p["params"][HEIGHT]: p for p in r.summary["points"]}
        zs = [z_diff(mean_se(both[p["params"][HEIGHT]], "normalized"), mean_se(p, "normalized"))
              for p in f.summary["points"] if p["params"][HEIGHT] in both]
        higher = sum(z > Z_ONE for z in zs)
        lower = sum(z < -Z_ONE for z in zs)
        out.append(
            (
                "MD: the round obstacle blocks less than the flat one",
                f"round above flat by > 2 SE at {higher} of {len(zs)} heights, below at {lower}",
                "reproduced" if higher > lower and higher > 0 else "not reproduced",
                f"{MD_ROUND}/, {MD_FLAT}/",
            )
        )
    if r:
        jo = mean_se(r.summary["references"][0], "flow_rate")
        out.append(
            (
                "MD: `J_o` ≈ 0.0319 per time unit (monodisperse)",
                f"{fmt(*jo, digits=4)}: {jo[0] / 0.0319:.1f} times the paper's, at SPEC's `g = 1e-4` and time unit",
                "reproduced" if abs(jo[0] - 0.0319) < max(Z_ONE * jo[1], 0.05 * 0.0319) else "not reproduced",
                f"{MD_ROUND}/",
            )
        )
    b = study(MD_BI)
    if r and b:
        ratio = mean_se(b.summary["references"][0], "flow_rate")
        mono = mean_se(r.summary["references"][0], "flow_rate")
        q = ratio[0] / mono[0] if mono[0] > 0 else math.nan
        dq = q * math.hypot(ratio[1] / ratio[0], mono[1] / mono[0]) if q > 0 else math.nan
        out.append(
            (
                "MD: the mixture's `J_o` is 27% above the monodisperse one",
                f"ratio {q:.3f} ± {dq:.3f} ({(q - 1.27) / dq:+.1f} SE from 1.27)",
                "reproduced" if abs(q - 1.27) < Z_ONE * dq else "not reproduced",
                f"{MD_ROUND}/, {MD_BI}/",
            )
        )
    if r:
        c = md_curve(r)
        at10 = next((p for p in c.usable() if p["params"][HEIGHT] == 10.0), None)
        if at10:
            v = mean_se(at10, "normalized")
            out.append(
                (
                    "MD: `J_a/J_o` ≳ 0.6 at H/d ≈ 10",
                    fmt(*v),
                    "reproduced" if v[0] + Z_ONE * v[1] >= 0.6 else "not reproduced",
                    f"{MD_ROUND}/",
                )
            )
        cross = crossing(c.points)
        pk = c.peak(*MD_WINDOW) if has_local_peak(c, *MD_WINDOW) else None
        if cross and pk:
            h, dh = cross
            ok = h < pk["params"][HEIGHT] and (pk["params"][HEIGHT] - h) > Z_ONE * dh
            out.append(
                (
                    "MD: `J_i/J_o` passes 1 before the `J_a` peak",
                    f"`J_i/J_o` = 1 at {h:.2f} ± {dh:.2f}; peak at {pk['params'][HEIGHT]:g}",
                    "reproduced" if ok else "not reproduced",
                    f"{MD_ROUND}/",
                )
            )
        if pk:
            # the obstacle's height read to its lower edge: every H moves down by D/2
            edge = pk["params"][HEIGHT] - 9.296 / 2
            out.append(
                (
                    "(hypothesis) the paper's H is measured to the obstacle's lower edge",
                    f"our peak's centre height {pk['params'][HEIGHT]:g} is {edge:.2f} to the edge; the paper's peak is at 12",
                    "rejected" if abs(edge - 12) > 1 else "consistent",
                    f"{MD_ROUND}/",
                )
            )
    return out


def block_md_hypotheses() -> str:
    """Each hypothesis run against the paper's MD curve: its peak (the paper:
    a local peak below 1 at H/d 11 to 12; 11.4 for the mixture) and
    `J_a/J_o` at H/d = 10 (the paper: about 0.6 or more)."""
    rows = [
        "| hypothesis | `J_o` | `J_a/J_o` at H/d = 10 | peak `J_a/J_o` (H/d) | onto the paper's curve? | folder |",
        "|---|---|---|---|---|---|",
    ]
    for name, what in MD_HYPOTHESES:
        s = study(name)
        if s is None:
            rows.append(f"| {what} | not run yet | — | — | — | `{name}/` |")
            continue
        scale = D_LARGE if "bidisperse" in name else 1.0
        c = md_curve(s)
        lo, hi = MD_WINDOW[0] * scale, MD_WINDOW[1] * scale
        pk = c.peak(lo, hi) if has_local_peak(c, lo, hi) else None
        at10 = next((p for p in c.usable() if abs(p["params"][HEIGHT] / scale - 10.0) < 1e-9), None)
        v10 = mean_se(at10, "normalized") if at10 else (math.nan, math.nan)
        where = (11.4, 11.4) if scale != 1.0 else (11.0, 12.0)
        on = (
            pk is not None
            and where[0] - 0.5 <= pk["params"][HEIGHT] / scale <= where[1] + 0.5
            and v10[0] + Z_ONE * v10[1] >= 0.6
        )
        peak = f"{fmt(*mean_se(pk, 'normalized'))} ({pk['params'][HEIGHT] / scale:.3g})" if pk else "no local peak"
        rows.append(
            f"| {what} | {fmt(*mean_se(s.summary['references'][0], 'flow_rate'), digits=4)} | {fmt(*v10)} | {peak} | "
            f"{'yes' if on else 'no'} | `{name}/` |"
        )
    return "\n".join(rows)


# ---------------------------------------------------------------- multi-egress

MULTI = "multi-egress"


def multi_rows(s: Study) -> list[tuple[float, str, int, int]]:
    """(α, where, multi-egress events, egress events) for each point and reference."""
    rows = []
    for kind, entries in (("H/d = 13.5", s.summary["points"]), ("no obstacle", s.summary.get("references", []))):
        for e in entries:
            o = e.get("observers", {}).get("EgressIntervals")
            if o is not None:
                rows.append((e["params"][ALPHA], kind, o["multi_egress_events"], o["events"]))
    return sorted(rows)


def fraction(k: int, n: int) -> tuple[float, float]:
    f = k / n if n else math.nan
    return f, math.sqrt(f * (1 - f) / n) if n else math.nan


def multi_table(s: Study) -> str:
    rows = ["| α | obstacle | egress events | with more than one disc | fraction |", "|---|---|---|---|---|"]
    for alpha, kind, k, n in multi_rows(s):
        f, se = fraction(k, n)
        rows.append(f"| {alpha} | {kind} | {n} | {k} | {100 * f:.2f}% ± {100 * se:.2f}% |")
    return "\n".join(rows)


def multi_claim(s: Study) -> tuple[str, str, str]:
    """The paper's "less than 1%" is of all its data: the pooled fraction."""
    rows = multi_rows(s)
    f, se = fraction(sum(r[2] for r in rows), sum(r[3] for r in rows))
    high = [r for r in rows if fraction(r[2], r[3])[0] - Z_ONE * fraction(r[2], r[3])[1] > 0.01]
    if f + Z_ONE * se < 0.01:
        verdict = "reproduced"
    elif f - Z_ONE * se > 0.01:
        verdict = "not reproduced"
    else:
        verdict = "undecided at these statistics"
    above = "; above 1% by 2 SE: " + ", ".join(f"α = {r[0]} ({r[1]})" for r in high) if high else ""
    return (
        "multi-particle egress is under 1% of egress events",
        f"{100 * f:.2f}% ± {100 * se:.2f}% of all {sum(r[3] for r in rows)} events{above}",
        verdict,
    )


# ---------------------------------------------------------------- EOS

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
    text = (VALIDATION / s.name / "scenario.toml").read_text()
    try:
        import tomllib  # Python 3.11 and later
    except ImportError:  # the resolved scenario writes `count = N` in each [[particles]]
        return sum(int(m) for m in re.findall(r"^count = (\d+)$", text, re.M))
    return sum(p["count"] for p in tomllib.loads(text)["particles"])


# ---------------------------------------------------------------- claims


def claim_rows(name: str, label: str, verdicts) -> list[str]:
    """The claims table's rows of one folder: `verdicts(study)`, or one row
    saying it has not run."""
    s = study(name)
    if s is None:
        return [f"| {label} | not run yet | — | `{name}/` |"]
    return [f"| {claim} | {number} | {verdict} | `{name}/` |" for claim, number, verdict in verdicts(s)]


def block_claims() -> str:
    rows = ["| the paper says | discflow | verdict | folder |", "|---|---|---|---|"]
    if (VALIDATION / FIG1B / "snapshot.png").is_file():
        rows.append(
            f"| Fig. 1b: the hopper at α = 0.128, discs coloured by `n_hit` / `n_no_hit` | drawn: `{FIG1B}/snapshot.png` | "
            f"not testable from the paper's text (its figure is not in the source) | `{FIG1B}/` |"
        )
    s2 = study(FIG2)
    if s2 is None:
        rows.append(f"| Fig. 2 (α = 1.0): arches form and break | not run yet | — | `{FIG2}/` |")
    else:
        claim, number, verdict = fig2_claim(s2)
        rows.append(f"| {claim} | {number} | {verdict} | `{FIG2}/` |")
    s = study(FIG3)
    if s is None:
        rows.append(f"| Fig. 3: the six driving strengths | not run yet | — | `{FIG3}/` |")
    else:
        for claim, number, verdict in fig3_verdicts(fig3_curves(s)):
            rows.append(f"| Fig. 3, {claim} | {number} | {verdict} | `{FIG3}/` |")
    for name, fig, alpha in ((FIG4A, "4a", 0.333), (FIG5A, "5a", 0.439)):
        rows += claim_rows(name, f"Fig. {fig} (α = {alpha}): `J_a/J_o` and `J_i/J_o`", lambda s, a=alpha: ji_verdicts(s, a))
    for claim, number, verdict, folder in md_claims():
        folders = ", ".join(f"`{f.strip().rstrip('/')}/`" for f in folder.split(","))
        rows.append(f"| {claim} | {number} | {verdict} | {folders} |")
    ccdfs = {0.333: study(FIG4B), 0.439: study(FIG5B)}
    for name, fig, alpha in ((FIG4B, "4b", 0.333), (FIG5B, "5b", 0.439)):
        rows += claim_rows(name, f"Fig. {fig} (α = {alpha}): the CCDF of egress intervals", lambda s, a=alpha: ccdf_verdicts(s, a))
    if all(ccdfs.values()):
        v = hit_verdict(ccdfs[0.333], ccdfs[0.439])
        if v:
            rows.append(f"| {v[0]} | {v[1]} | {v[2]} | `{FIG4B}/`, `{FIG5B}/` |")
    m = study(MULTI)
    if m is None:
        rows.append(f"| multi-particle egress under 1% | not run yet | — | `{MULTI}/` |")
    else:
        claim, number, verdict = multi_claim(m)
        rows.append(f"| {claim} | {number} | {verdict} | `{MULTI}/` |")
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
    return "\n".join(rows)


BLOCKS = {
    "claims": block_claims,
    "campaign": lambda: block_campaign(),  # defined below BLOCKS
    "eos": block_eos,
    "fig2": lambda: block_of(FIG2, fig2_table),
    "fig3": block_fig3,
    "fig4a": lambda: block_of(FIG4A, ji_table),
    "fig4b": lambda: block_of(FIG4B, ccdf_table),
    "fig5a": lambda: block_of(FIG5A, ji_table),
    "fig5b": lambda: block_of(FIG5B, ccdf_table),
    "md-dt": lambda: block_of(MD_DT, md_dt_table),
    "md-round": lambda: block_of(MD_ROUND, md_table),
    "md-flat": lambda: block_of(MD_FLAT, md_table),
    "md-bidisperse": lambda: block_of(MD_BI, lambda s: md_table(s, D_LARGE)),
    "md-hypotheses": block_md_hypotheses,
    "multi-egress": lambda: block_of(MULTI, multi_table),
}


def block_campaign() -> str:
    """Every study of the campaign and whether its results are in."""
    rows = ["| study | what | status |", "|---|---|---|"]
    for args in sorted(VALIDATION.glob("*/args")):
        name = args.parent.name
        what = next((l[1:].strip() for l in args.read_text().splitlines() if l.startswith("#")), "")
        s = study(name)
        if s is not None:
            status = f"done {s.date} at {s.commit}"
        else:
            kept = len(list((args.parent / "partial" / "replicas").glob("*.json")))
            status = f"pending ({kept} replicas kept in `partial/`)" if kept else "pending"
        what = what.replace("|", "\\|")
        rows.append(f"| `{name}/` | {what} | {status} |")
    return "\n".join(rows)


# ---------------------------------------------------------------- document

MARKER = re.compile(r"<!-- report: ([\w-]+) -->\n(.*?)<!-- end report: \1 -->", re.S)


def regenerate(text: str) -> tuple[str, list[str]]:
    """The document with every block regenerated, and the names of unknown blocks."""
    unknown = []

    def replace(m: re.Match) -> str:
        name = m.group(1)
        if name not in BLOCKS:
            unknown.append(name)
            return m.group(0)
        return f"<!-- report: {name} -->\n{BLOCKS[name]().rstrip()}\n<!-- end report: {name} -->"

    return MARKER.sub(replace, text), unknown


def redraw_figures() -> None:
    binary = os.environ.get("DISCFLOW", str(ROOT / "target/release/discflow"))
    for summary in sorted(VALIDATION.glob("*/summary.json")):
        subprocess.run([binary, "plot", str(summary.parent)], check=True)


def main(argv: list[str]) -> int:
    mode = argv[1] if len(argv) > 1 else "--diff"
    if mode not in ("--diff", "--write", "--check", "--figures"):
        print(__doc__, file=sys.stderr)
        return 2
    if mode == "--figures":
        redraw_figures()
        mode = "--write"
    old = DOCUMENT.read_text()
    new, unknown = regenerate(old)
    if unknown:
        print(f"VALIDATION.md: unknown report blocks {unknown}; known: {sorted(BLOCKS)}", file=sys.stderr)
        return 1
    missing = sorted(set(BLOCKS) - {m.group(1) for m in MARKER.finditer(old)})
    if missing:
        print(f"VALIDATION.md: no block for {missing}", file=sys.stderr)
        return 1
    if mode == "--write":
        DOCUMENT.write_text(new)
        return 0
    if new == old:
        print("VALIDATION.md agrees with validation/")
        return 0
    diff = difflib.unified_diff(old.splitlines(), new.splitlines(), "VALIDATION.md", "regenerated", lineterm="")
    print("\n".join(diff))
    if mode == "--check":
        print("\nVALIDATION.md disagrees with the data in validation/: run python3 validation/report.py --write", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
