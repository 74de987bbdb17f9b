"""A flow-rate curve against the obstacle's height, and what verdicts read
off it: its peak, its largest fall, where `J_i/J_o` crosses 1."""

from __future__ import annotations

import math

from .stats import Z_MANY, mean_se, most_clogged, z_diff

HEIGHT = "boundaries.1.height"
ALPHA = "model.proposal.alpha"


class Curve:
    """J_a/J_o against H at one α, with its clogged and bimodal points."""

    def __init__(self, alpha: float, points: list[dict], reference: dict):
        self.alpha = alpha
        self.points = sorted(points, key=lambda p: p["params"][HEIGHT])
        self.reference = reference

    def usable(self) -> list[dict]:
        """Points where most replicas flowed: the ones verdicts use."""
        return [p for p in self.points if not most_clogged(p)]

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


def has_local_peak(c: Curve, lo: float = 12.5, hi: float = 15.0) -> bool:
    pk = c.peak(lo, hi)
    if pk is None:
        return False
    drop = c.largest_drop(after=pk["params"][HEIGHT])
    return drop is not None and drop[0] > Z_MANY


def local_peak(c: Curve, lo: float, hi: float) -> dict | None:
    """The highest point between heights `lo` and `hi` after which `J_a`
    falls significantly (by more than Z_MANY standard errors, to any higher
    height): a local maximum, even where the curve later rises above it."""
    pts = [p for p in c.usable() if not math.isnan(mean_se(p, "normalized")[0])]
    best = None
    for k, a in enumerate(pts):
        if not lo <= a["params"][HEIGHT] <= hi:
            continue
        falls = any(z_diff(mean_se(a, "flow_rate"), mean_se(b, "flow_rate")) > Z_MANY for b in pts[k + 1 :])
        if falls and (best is None or a["normalized"]["mean"] > best["normalized"]["mean"]):
            best = a
    return best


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
