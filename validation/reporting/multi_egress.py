"""The share of egress events in which more than one disc left: the paper
says under 1%."""

from __future__ import annotations

import math

from .curve import ALPHA
from .folders import Study, block_of, claim_rows
from .stats import Z_ONE, fraction

MULTI = "multi-egress"


def multi_rows(s: Study) -> list[tuple[float, str, int, int, float]]:
    """(α, where, multi-egress events, egress events, mean flow rate per
    cycle) for each point and reference."""
    rows = []
    for kind, entries in (("H/d = 13.5", s.summary["points"]), ("no obstacle", s.summary.get("references", []))):
        for e in entries:
            o = e.get("observers", {}).get("EgressIntervals")
            if o is not None:
                rows.append((e["params"][ALPHA], kind, o["multi_egress_events"], o["events"], e["flow_rate"]["mean"]))
    return sorted(rows)


def poisson_multi(rate: float) -> float:
    """The fraction of egress cycles with more than one disc if the discs
    left independently, `rate` a cycle: P(≥ 2) / P(≥ 1) of a Poisson law."""
    none = math.exp(-rate)
    return (1 - none * (1 + rate)) / (1 - none) if rate > 0 else 0.0


def multi_table(s: Study) -> str:
    rows = [
        "| α | obstacle | egress events | with more than one disc | fraction | independent egress (Poisson at `J`) | difference (SE) |",
        "|---|---|---|---|---|---|---|",
    ]
    for alpha, kind, k, n, rate in multi_rows(s):
        f, se = fraction(k, n)
        poisson = poisson_multi(rate)
        z = (f - poisson) / se if se > 0 else math.nan
        rows.append(f"| {alpha} | {kind} | {n} | {k} | {100 * f:.2f}% ± {100 * se:.2f}% | {100 * poisson:.2f}% | {z:+.1f} |")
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
        verdict = "not testable at these statistics (within 2 SE of 1%)"
    above = "; above 1% by 2 SE: " + ", ".join(f"α = {r[0]} ({r[1]})" for r in high) if high else ""
    return (
        "multi-particle egress is under 1% of egress events",
        f"{100 * f:.2f}% ± {100 * se:.2f}% of all {sum(r[3] for r in rows)} events{above}",
        verdict,
    )


def claims() -> list[str]:
    return claim_rows(MULTI, "multi-particle egress under 1%", lambda s: [multi_claim(s)])


BLOCKS = {"multi-egress": lambda: block_of(MULTI, multi_table)}
