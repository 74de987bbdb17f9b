"""The MD appendix: `J_a/J_o` for the soft discs (monodisperse with a round
or flat obstacle, bidisperse), `J_o`'s independence of `dt`, and the
hypotheses that might move the MD curve onto the paper's."""

from __future__ import annotations

import math

from .curve import HEIGHT, Curve, companion, crossing, local_peak
from .folders import Study, block_of, folder, study
from .stats import DISPERSED, Z_ONE, dispersed_line, dispersed_list, dispersion, fmt, mean_se, mark, seed_values, z_diff

MD_DT, MD_ROUND, MD_FLAT, MD_BI = "md-dt-independence", "md-mono-round", "md-mono-flat", "md-bidisperse-round"
# the mixture's narrow peak again, on a finer grid around it
MD_BI_FINE = "md-bidisperse-fine"
# the gravity that gives the paper's J_o (g = 8e-7), and its dt check
MD_WEAK, MD_WEAK_DT = "md-weak-gravity", "md-weak-gravity-dt"
# whether the hopper is steady there, under SPEC's ShiftUp and under
# TopWindow (no overlap on re-entry); the curve with TopWindow
MD_DRAIN, MD_WEAK_TW = "md-weak-gravity-drain", "md-weak-gravity-topwindow"
REINJECTION = "reinjection.type"
PAPER_JO = 0.0319  # the paper's monodisperse J_o, per time unit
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
    points = sorted(s.summary["points"], key=lambda p: p["params"][HEIGHT])
    for p in points:
        line = (
            f"| {p['params'][HEIGHT] / scale:.4g} | {fmt(*mean_se(p, 'flow_rate'), digits=4)} | "
            f"{fmt(*mean_se(p, 'normalized'))}{mark(p)} | {p['clogged']}/{p['runs']} |"
        )
        if has_ji:
            c = companion(p)
            line += f" {fmt(*mean_se(c, 'normalized')) if c else '—'} |"
        rows.append(line)
    ref = s.summary["references"][0]
    jo = mean_se(ref, "flow_rate")
    table = "\n".join(rows) + f"\n\n`J_o = {fmt(*jo, digits=5)}` per time unit."
    dispersed = [dispersed_line(f"H/d = {p['params'][HEIGHT] / scale:.4g}", p, jo[0]) for p in points]
    if any(dispersed):
        table += "\n\n" + dispersed_list(dispersed, "`J_a/J_o`")
    return table


def md_dt_table(s: Study) -> str:
    pts = sorted(s.summary["points"], key=lambda p: p["params"]["model.dt"])
    rows = ["| `dt` | `J_o` (per time unit) | against the smallest `dt` (SE) |", "|---|---|---|"]
    for p in pts:
        z = z_diff(mean_se(p, "flow_rate"), mean_se(pts[0], "flow_rate"))
        rows.append(f"| {p['params']['model.dt']:g} | {fmt(*mean_se(p, 'flow_rate'), digits=5)} | {z:+.1f} |")
    return "\n".join(rows)


def blocks_of(point: dict) -> list[tuple[float, float]]:
    """A point's FlowRate blocks: (mean, standard error) across replicas."""
    fr = point["observers"]["FlowRate"]
    nan = float("nan")
    return [(m, nan if e is None else e) for m, e in zip(fr["block_rates"], fr["block_rates_stderr"])]


def steadiness(point: dict) -> tuple[tuple[float, float], tuple[float, float], float]:
    """The last block against the blocks between the first (the lattice
    start collapsing) and the last: their mean, the last, and the
    difference in standard errors."""
    blocks = blocks_of(point)
    middle = blocks[1:-1]
    m = sum(b[0] for b in middle) / len(middle)
    se = math.sqrt(sum(b[1] ** 2 for b in middle)) / len(middle)
    last = blocks[-1]
    return (m, se), last, z_diff(last, (m, se))


def drain_table(s: Study) -> str:
    pts = sorted(s.summary["points"], key=lambda p: p["params"][REINJECTION])
    names = [p["params"][REINJECTION] for p in pts]
    window = pts[0]["params"]["run.measure"]
    n = len(blocks_of(pts[0]))
    rows = ["| time units | " + " | ".join(f"`{x}`" for x in names) + " |", "|---" * (len(names) + 1) + "|"]
    for b in range(n):
        cells = [fmt(*blocks_of(p)[b], digits=4) for p in pts]
        rows.append(f"| {b * window / n:g}–{(b + 1) * window / n:g} | " + " | ".join(cells) + " |")
    lines = []
    for name, p in zip(names, pts):
        middle, last, z = steadiness(p)
        lines.append(
            f"- `{name}`: the last block {fmt(*last, digits=4)} against {fmt(*middle, digits=4)} "
            f"in the blocks between the first and the last ({z:+.1f} SE)."
        )
    text = "\n".join(rows) + "\n\nBlock rates per time unit, mean ± SE across the replicas.\n\n" + "\n".join(lines)
    return text + in_flight_table(s)


def in_flight_table(s: Study) -> str:
    """Where the discs of one ShiftUp replica were (`in-flight.csv`, written
    by the folder's in_flight.py from a trajectory), every other frame."""
    path = folder(s.name) / "in-flight.csv"
    if not path.is_file():
        return ""
    lines = path.read_text().splitlines()[1:]
    rows = [
        "| time units | discs in the hopper | above the top border | highest disc (y/d) | median speed (d per time unit) |",
        "|---|---|---|---|---|",
    ]
    for line in lines[::2]:
        t, inside, above, top, median, _ = line.split(",")
        rows.append(f"| {t} | {inside} | {above} | {top} | {median} |")
    return (
        f"\n\nWhere the discs of the `ShiftUp` replica 0 were (`{s.name}/in-flight.csv`, "
        "from a trajectory of the same run; its `in_flight.py` gives the command):\n\n" + "\n".join(rows)
    )


def drain_claims() -> list[Claim]:
    s = study(MD_DRAIN)
    if s is None:
        return []
    out = []
    for p in sorted(s.summary["points"], key=lambda p: p["params"][REINJECTION]):
        middle, last, z = steadiness(p)
        out.append(
            (
                f"(our check) MD at g = 8e-7: the flow is steady through 168,000 time units with `{p['params'][REINJECTION]}` reinjection",
                f"last block {fmt(*last, digits=4)} against {fmt(*middle, digits=4)} before it ({z:+.1f} SE)",
                "holds" if abs(z) < Z_ONE else "does not hold",
                f"{MD_DRAIN}/",
            )
        )
    return out


def shiftup_drains() -> bool:
    """Whether the drain study found SPEC's ShiftUp hopper unsteady at
    g = 8e-7 (then the ShiftUp curve there tests nothing)."""
    s = study(MD_DRAIN)
    if s is None:
        return False
    shift = [p for p in s.summary["points"] if p["params"][REINJECTION] == "ShiftUp"]
    return bool(shift) and abs(steadiness(shift[0])[2]) >= Z_ONE


def span(where: tuple[float, float]) -> str:
    return f"{where[0]:g}" if where[0] == where[1] else f"{where[0]:g}–{where[1]:g}"


def md_peak_claims(name: str, what: str, scale: float, where: tuple[float, float]) -> list[tuple[str, str, str]]:
    s = study(name)
    if s is None:
        return [(f"MD, {what}: a local peak below 1 at H/d ≈ {span(where)}", "not run yet", "—")]
    c = md_curve(s)
    lo, hi = MD_WINDOW[0] * scale, MD_WINDOW[1] * scale
    # the highest point the curve falls after, else the highest point
    local_pk = local_peak(c, lo, hi)
    pk = local_pk or c.peak(lo, hi)
    if pk is None:
        return [(f"MD, {what}: a local peak", "no usable point", "not testable")]
    r, h = mean_se(pk, "normalized"), pk["params"][HEIGHT] / scale
    local = local_pk is not None
    below = (r[0] - 1) / r[1] < -Z_ONE
    place = where[0] - 0.5 <= h <= where[1] + 0.5
    jo = mean_se(s.summary["references"][0], "flow_rate")[0]
    seeds = ""
    if dispersion(pk) > DISPERSED:
        # a standard error does not describe two modes: the replicas do
        seeds = f" (bimodal across seeds, each replica: {seed_values(pk, jo)})"
    return [
        (
            f"MD, {what}: a local peak below 1 at H/d ≈ {span(where)}",
            f"{'local max' if local else 'max'} {fmt(*r)} at {h:.3g}{seeds}; "
            + ("falls after it" if local else "no significant fall after it"),
            "reproduced" if local and below and place else ("the shape holds, not the place" if local and below else "not reproduced"),
        )
    ]


def dt_claim(name: str, gravity: str) -> tuple[str, str, str, str] | None:
    """J_o at the largest dt against the smallest, at one gravity."""
    d = study(name)
    if d is None:
        return None
    pts = sorted(d.summary["points"], key=lambda p: p["params"]["model.dt"])
    z = z_diff(mean_se(pts[-1], "flow_rate"), mean_se(pts[0], "flow_rate"))
    return (
        f"(our check) MD `J_o` at g = {gravity} does not depend on `dt` up to {pts[-1]['params']['model.dt']:g}",
        f"`dt` = {pts[-1]['params']['model.dt']:g} against {pts[0]['params']['model.dt']:g}: {z:+.1f} SE",
        "holds" if abs(z) < Z_ONE else "does not hold",
        f"{name}/",
    )


def jo_claim(s: Study, where: str, name: str) -> tuple[str, str, str, str]:
    jo = mean_se(s.summary["references"][0], "flow_rate")
    return (
        f"MD: `J_o` ≈ {PAPER_JO} per time unit (monodisperse), {where}",
        f"{fmt(*jo, digits=4)}: {jo[0] / PAPER_JO:.2f} times the paper's ({(jo[0] - PAPER_JO) / jo[1]:+.1f} SE)",
        "reproduced" if abs(jo[0] - PAPER_JO) < max(Z_ONE * jo[1], 0.05 * PAPER_JO) else "not reproduced",
        f"{name}/",
    )


Claim = tuple[str, str, str, str]  # (the paper's claim, discflow's number, verdict, folders)


def peak_rows(name: str, what: str, scale: float, where: tuple[float, float]) -> list[Claim]:
    return [(*claim, name) for claim in md_peak_claims(name, what, scale, where)]


def fine_peak_claim(s: Study) -> Claim:
    """Whether the mixture's peak stands on the finer grid: its middle
    height above both neighbours, each seed's value given where the seeds
    split into two modes."""
    jo = mean_se(s.summary["references"][0], "flow_rate")[0]
    pts = sorted(s.summary["points"], key=lambda p: p["params"][HEIGHT])

    def value(p: dict) -> str:
        text = f"{fmt(*mean_se(p, 'normalized'))} at {p['params'][HEIGHT] / D_LARGE:g}"
        if dispersion(p) > DISPERSED:
            text += f" (bimodal, each seed: {seed_values(p, jo)})"
        return text

    lo, mid, hi = pts[0], pts[len(pts) // 2], pts[-1]
    claim = (
        f"(our check) the mixture's local peak stands between H/d_l = {lo['params'][HEIGHT] / D_LARGE:g} "
        f"and {hi['params'][HEIGHT] / D_LARGE:g}"
    )
    values = "; ".join(value(p) for p in pts)
    if dispersion(mid) > DISPERSED:
        # two modes: a mean says neither; count the seeds of the middle
        # height that flow faster than every seed of both neighbours
        def flows(p: dict) -> list[float]:
            return [x["flow_rate"] for x in p["replicas"] if not x["clogged"]]

        top = max(flows(lo) + flows(hi))
        above, n = sum(f > top for f in flows(mid)), len(flows(mid))
        verdict = "holds" if above == n else ("does not hold" if above == 0 else f"holds in {above} of {n} seeds")
        return claim, values + f"; {above} of {n} seeds of the middle above every seed of both neighbours", verdict, f"{MD_BI_FINE}/"
    # J_o is common to the three: compare J_a
    rise = z_diff(mean_se(mid, "flow_rate"), mean_se(lo, "flow_rate"))
    fall = z_diff(mean_se(mid, "flow_rate"), mean_se(hi, "flow_rate"))
    return (
        claim,
        values + f"; the middle above its neighbours by {rise:+.1f} and {fall:+.1f} SE",
        "holds" if rise > Z_ONE and fall > Z_ONE else "does not hold",
        f"{MD_BI_FINE}/",
    )


def by_height(first: list[dict], second: list[dict]) -> list[tuple[float, tuple[float, float], tuple[float, float]]]:
    """`J_a/J_o` (mean, SE) of two curves at the heights both ran, ascending."""
    at = {p["params"][HEIGHT]: p for p in first}
    both = [p for p in second if p["params"][HEIGHT] in at]
    return [
        (p["params"][HEIGHT], mean_se(at[p["params"][HEIGHT]], "normalized"), mean_se(p, "normalized"))
        for p in sorted(both, key=lambda p: p["params"][HEIGHT])
    ]


def round_against_flat(r: Study, f: Study) -> Claim:
    """"Blocks less": `J_a/J_o` higher at the heights both ran, point by point."""
    zs = [z_diff(a, b) for _, a, b in by_height(r.summary["points"], f.summary["points"])]
    higher, lower = sum(z > Z_ONE for z in zs), sum(z < -Z_ONE for z in zs)
    return (
        "MD: the round obstacle blocks less than the flat one",
        f"round above flat by > 2 SE at {higher} of {len(zs)} heights, below at {lower}",
        "reproduced" if higher > lower and higher > 0 else "not reproduced",
        f"{MD_ROUND}/, {MD_FLAT}/",
    )


def round_flat_table(f: Study) -> str:
    """The flat obstacle's `J_a/J_o` against the round one's, height by height."""
    r = study(MD_ROUND)
    if r is None:
        return f"*`validation/{MD_ROUND}/` has not run: nothing to compare with.*"
    rows = [
        "| H/d | round (`md-mono-round/`) | flat (`md-mono-flat/`) | flat / round − 1 | difference (SE) |",
        "|---|---|---|---|---|",
    ]
    rows += compared_rows(r, f)
    return "\n".join(rows) + f"\n\nThe round column is `{MD_ROUND}/`'s curve (run on {r.date} at commit {r.commit})."


def compared_rows(base: Study, other: Study, scale: float = 1.0) -> list[str]:
    """Table rows of `other`'s `J_a/J_o` against `base`'s at the heights both
    ran (heights over `scale`): both values, the relative difference and the
    difference in standard errors."""
    return [
        f"| {h / scale:.4g} | {fmt(*a)} | {fmt(*b)} | {100 * (b[0] / a[0] - 1):+.1f}% | {z_diff(b, a):+.1f} |"
        for h, a, b in by_height(base.summary["points"], other.summary["points"])
    ]


# The obstacle hypothesis changes only the obstacle, which a reference run
# lacks: its reference is SPEC's mixture without obstacle, the same runs as
# the mixture study's reference (4 of its 6 replicas).
MD_BI_REF = "md-hyp-bidisperse-obstacle-small-units"


def reference_jo(s: Study) -> tuple[float, float]:
    return mean_se(s.summary["references"][0], "flow_rate")


def jo_ratio(r: Study, b: Study) -> tuple[float, float]:
    """The mixture's `J_o` over the monodisperse one, with its error."""
    mix, mono = reference_jo(b), reference_jo(r)
    q = mix[0] / mono[0] if mono[0] > 0 else math.nan
    return q, q * math.hypot(mix[1] / mix[0], mono[1] / mono[0]) if q > 0 else math.nan


def mixture_ratio(r: Study, b: Study) -> Claim:
    q, dq = jo_ratio(r, b)
    return (
        "MD: the mixture's `J_o` is 27% above the monodisperse one",
        f"ratio {q:.3f} ± {dq:.3f} ({(q - 1.27) / dq:+.1f} SE from 1.27)",
        "reproduced" if abs(q - 1.27) < Z_ONE * dq else "not reproduced",
        f"{MD_ROUND}/, {b.name}/",
    )


def round_curve_claims(r: Study) -> list[Claim]:
    """What the monodisperse round-obstacle curve says besides its peak:
    `J_a/J_o` at H/d = 10, where `J_i/J_o` passes 1, and the lower-edge
    reading of H."""
    out = []
    c = md_curve(r)
    at10 = next((p for p in c.usable() if p["params"][HEIGHT] == 10.0), None)
    if at10:
        v = mean_se(at10, "normalized")
        ok = v[0] + Z_ONE * v[1] >= 0.6
        out.append(("MD: `J_a/J_o` ≳ 0.6 at H/d ≈ 10", fmt(*v), "reproduced" if ok else "not reproduced", f"{MD_ROUND}/"))
    cross = crossing(c.points)
    pk = local_peak(c, *MD_WINDOW)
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


def gravity_pairs(r: Study, tw: Study) -> list[tuple[float, tuple[float, float], tuple[float, float], float]]:
    """`J_a/J_o` at the heights both curves ran: at SPEC's g = 1e-4 (ShiftUp)
    and at g = 8e-7 (TopWindow), and their difference in standard errors."""
    return [(h, a, b, z_diff(b, a)) for h, a, b in by_height(md_curve(r).usable(), md_curve(tw).usable())]


def gravity_table(tw: Study) -> str:
    r = study(MD_ROUND)
    if r is None:
        return f"The curve at g = 1e-4 (`{MD_ROUND}/`) is not run yet."
    rows = ["| H/d | `J_a/J_o` at g = 1e-4 (ShiftUp) | at g = 8e-7 (TopWindow) | difference (SE) |", "|---|---|---|---|"]
    for h, a, b, z in gravity_pairs(r, tw):
        rows.append(f"| {h:g} | {fmt(*a)} | {fmt(*b)} | {z:+.1f} |")
    return "\n".join(rows) + f"\n\nThe first column is `{MD_ROUND}/`'s curve (run on {r.date} at commit {r.commit})."


def gravity_claim(r: Study, tw: Study) -> Claim | None:
    pairs = gravity_pairs(r, tw)
    if not pairs:
        return None
    off = sum(abs(z) > Z_ONE for *_, z in pairs)
    h, a, b, z = max(pairs, key=lambda t: abs(t[3]))
    rel = (b[0] - a[0]) / a[0]
    return (
        "(our check) MD `J_a/J_o` is the same at g = 8e-7 (TopWindow) as at SPEC's g = 1e-4",
        f"within 2 SE at {len(pairs) - off} of {len(pairs)} heights; the largest difference {rel:+.1%} ({z:+.1f} SE) at H/d = {h:g}",
        "holds" if not off else "does not hold",
        f"{MD_ROUND}/, {MD_WEAK_TW}/",
    )


def md_claims() -> list[Claim]:
    out = [c for c in (dt_claim(MD_DT, "1e-4"), dt_claim(MD_WEAK_DT, "8e-7")) if c]
    out += peak_rows(MD_ROUND, "mono, round obstacle", 1.0, (12, 12))
    out += peak_rows(MD_FLAT, "mono, flat obstacle", 1.0, (11, 12))
    out += peak_rows(MD_BI, "bidisperse, round obstacle (H/d_l)", D_LARGE, (11.4, 11.4))
    fine = study(MD_BI_FINE)
    if fine:
        out.append(fine_peak_claim(fine))
    r, f, w, b = study(MD_ROUND), study(MD_FLAT), study(MD_WEAK), study(MD_BI)
    if r and f:
        out.append(round_against_flat(r, f))
    if r:
        out.append(jo_claim(r, "at SPEC's g = 1e-4", MD_ROUND))
    weak = []
    if w:
        weak.append(jo_claim(w, "at g = 8e-7", MD_WEAK))
    weak += peak_rows(MD_WEAK, "mono, round obstacle, at g = 8e-7", 1.0, (12, 12))
    if shiftup_drains():
        # the hopper empties into the sky under ShiftUp there: its numbers
        # are not a steady flow's
        weak = [(c, n, f"not testable (the flow is not steady: `{MD_DRAIN}/`)", f) for c, n, _, f in weak]
    out += drain_claims() + weak
    tw = study(MD_WEAK_TW)
    if tw:
        out.append(jo_claim(tw, "at g = 8e-7, re-entry without overlap (TopWindow)", MD_WEAK_TW))
    out += peak_rows(MD_WEAK_TW, "mono, round obstacle, at g = 8e-7, re-entry without overlap", 1.0, (12, 12))
    gravity = gravity_claim(r, tw) if r and tw else None
    if gravity:
        out.append(gravity)
    mixture = b or study(MD_BI_REF)
    if r and mixture:
        out.append(mixture_ratio(r, mixture))
    if r:
        out += round_curve_claims(r)
    return out


def block_md_ratio() -> str:
    """The bidisperse/monodisperse `J_o` ratio, and the mixture's `J_o` in
    the hypotheses' own reference runs against it."""
    r, b = study(MD_ROUND), study(MD_BI)
    if r is None or b is None:
        return f"*Not run yet: needs `validation/{MD_ROUND}/` and `validation/{MD_BI}/`.*"
    q, dq = jo_ratio(r, b)
    rows = [
        f"| | monodisperse (`{MD_ROUND}/`) | bidisperse (`{MD_BI}/`) | ratio (paper: 1.27) |",
        "|---|---|---|---|",
        f"| `J_o` (discs per time unit) | {fmt(*reference_jo(r), digits=5)} | {fmt(*reference_jo(b), digits=5)} | "
        f"**{q:.3f} ± {dq:.3f}** ({(q - 1.27) / dq:+.1f} SE from 1.27) |",
    ]
    others = []
    for name, what in [(MD_HYPOTHESES[1][0], "equal masses"), (MD_BI_REF, "SPEC's mixture, 4 other seeds")]:
        h = study(name)
        if h is not None:
            jo = reference_jo(h)
            others.append(
                f"- `{name}/` ({what}): `J_o` = {fmt(*jo, digits=4)}, "
                f"{z_diff(jo, reference_jo(b)):+.1f} SE from the mixture's; ratio {jo[0] / reference_jo(r)[0]:.3f}"
            )
    parts = [r.provenance(), b.provenance(), "\n".join(rows)]
    if others:
        parts.append("The mixture's `J_o` in the hypotheses' reference runs:\n\n" + "\n".join(others))
    return "\n\n".join(parts)


def block_md_hypotheses_by_height() -> str:
    """Each hypothesis's `J_a/J_o` against the run it changes one thing of
    (SPEC's monodisperse hopper or SPEC's mixture), at the heights both ran."""
    parts = []
    for name, what in MD_HYPOTHESES:
        h = study(name)
        base_name = MD_BI if "bidisperse" in name else MD_ROUND
        base = study(base_name)
        if h is None or base is None:
            parts.append(f"*{what}: not run yet (`{name}/`, against `{base_name}/`).*")
            continue
        scale = D_LARGE if base_name == MD_BI else 1.0
        unit = "H/`d_l`" if scale != 1.0 else "H/d"
        rows = [
            f"{what} (`{name}/`, run on {h.date} at commit {h.commit}) against `{base_name}/`:",
            "",
            f"| {unit} | `{base_name}/` | hypothesis | difference | (SE) |",
            "|---|---|---|---|---|",
        ]
        parts.append("\n".join(rows + compared_rows(base, h, scale)))
    return "\n\n".join(parts)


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
        pk = local_peak(c, lo, hi)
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


def claims() -> list[str]:
    rows = []
    for claim, number, verdict, where in md_claims():
        folders = ", ".join(f"`{f.strip().rstrip('/')}/`" for f in where.split(","))
        rows.append(f"| {claim} | {number} | {verdict} | {folders} |")
    return rows


BLOCKS = {
    "md-dt": lambda: block_of(MD_DT, md_dt_table),
    "md-weak": lambda: block_of(MD_WEAK, md_table),
    "md-weak-dt": lambda: block_of(MD_WEAK_DT, md_dt_table),
    "md-weak-drain": lambda: block_of(MD_DRAIN, drain_table),
    "md-weak-topwindow": lambda: block_of(MD_WEAK_TW, md_table),
    "md-gravity": lambda: block_of(MD_WEAK_TW, gravity_table),
    "md-round": lambda: block_of(MD_ROUND, md_table),
    "md-flat": lambda: block_of(MD_FLAT, md_table),
    "md-round-flat": lambda: block_of(MD_FLAT, round_flat_table),
    "md-bidisperse": lambda: block_of(MD_BI, lambda s: md_table(s, D_LARGE)),
    "md-bidisperse-fine": lambda: block_of(MD_BI_FINE, lambda s: md_table(s, D_LARGE)),
    "md-hypotheses": block_md_hypotheses,
    "md-hypotheses-by-height": block_md_hypotheses_by_height,
    "md-ratio": block_md_ratio,
}
