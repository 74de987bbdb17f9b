"""Figs. 1b and 2: the snapshot of the hopper, and the arches that clog the
200-disc hopper at α = 1.0."""

from __future__ import annotations

import math

from .folders import Study, block_of, claim_rows, folder
from .stats import fmt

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


def claims() -> list[str]:
    rows = []
    if (folder(FIG1B) / "snapshot.png").is_file():
        rows.append(
            f"| Fig. 1b: the hopper at α = 0.128, discs coloured by `n_hit` / `n_no_hit` | drawn: `{FIG1B}/snapshot.png` | "
            f"not testable from the paper's text (its figure is not in the source) | `{FIG1B}/` |"
        )
    return rows + claim_rows(FIG2, "Fig. 2 (α = 1.0): arches form and break", lambda s: [fig2_claim(s)])


BLOCKS = {"fig2": lambda: block_of(FIG2, fig2_table)}
