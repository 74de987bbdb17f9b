//! Curved wall pieces: circular arcs.

use glam::DVec2;

use super::{Aabb, Foot, Surface};

/// A wall along part of the circle of `radius` around `centre`, from its
/// start to its end counter-clockwise. Its distance is unsigned, like a
/// segment's: to the arc where the point's direction from the centre falls
/// within it, else to the nearer end point.
///
/// ```
/// use discflow_core::{DVec2, geometry::Arc};
///
/// // the upper half of the unit circle
/// let arc = Arc::new(DVec2::ZERO, 1.0, 0.0, std::f64::consts::PI);
/// assert!((arc.surface(DVec2::new(0.0, 3.0)).distance - 2.0).abs() < 1e-12);
/// // below the centre, the nearer end point (1, 0) or (-1, 0) is closest
/// assert!((arc.surface(DVec2::new(1.0, -1.0)).distance - 1.0).abs() < 1e-12);
/// assert!(arc.overlaps(DVec2::new(0.0, 1.3), 0.5) && !arc.overlaps(DVec2::new(0.0, -0.9), 0.5));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arc {
    /// Centre of the circle.
    pub centre: DVec2,
    /// Its radius, negative when the arc was given clockwise (its path then
    /// runs from its last point to its first): the flag costs no space, so
    /// an arc is no larger than a segment in the scene's cell lists.
    signed_radius: f64,
    /// Unit vector from the centre to the start.
    start: DVec2,
    /// Unit vector from the centre to the end; equal to `start` for the
    /// whole circle.
    end: DVec2,
}

/// How much of its circle an arc covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Span {
    /// At most half a turn.
    Narrow,
    /// More than half a turn, less than a whole one.
    Wide,
    /// The whole circle (a ring wall).
    Full,
}

/// The z component of `a × b`.
#[inline(always)]
fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

impl Arc {
    /// The arc from the angle `start` through `sweep` radians around
    /// `centre` (negative `sweep`: clockwise; `|sweep| >= 2π`: the whole
    /// circle; a path never makes a zero sweep, which would be one too).
    pub fn new(centre: DVec2, radius: f64, start: f64, sweep: f64) -> Self {
        let clockwise = sweep < 0.0;
        let (from, sweep) = if clockwise {
            (start + sweep, -sweep)
        } else {
            (start, sweep)
        };
        let to = if sweep >= std::f64::consts::TAU {
            from
        } else {
            from + sweep
        };
        Self {
            centre,
            signed_radius: if clockwise { -radius } else { radius },
            start: DVec2::new(from.cos(), from.sin()),
            end: DVec2::new(to.cos(), to.sin()),
        }
    }

    /// Its radius.
    #[inline(always)]
    pub fn radius(&self) -> f64 {
        self.signed_radius.abs()
    }

    #[inline(always)]
    fn clockwise(&self) -> bool {
        self.signed_radius < 0.0
    }

    /// How much of the circle it covers: the whole (its ends coincide), at
    /// most half (the end lies counter-clockwise of the start), or more.
    #[inline(always)]
    fn span(&self) -> Span {
        if self.end == self.start {
            Span::Full
        } else if cross(self.start, self.end) >= 0.0 {
            Span::Narrow
        } else {
            Span::Wide
        }
    }

    /// Where its path starts and ends, in the direction it was given.
    pub fn path_ends(&self) -> (DVec2, DVec2) {
        if self.clockwise() {
            (self.last(), self.first())
        } else {
            (self.first(), self.last())
        }
    }

    /// Its first point, counter-clockwise.
    pub fn first(&self) -> DVec2 {
        self.centre + self.radius() * self.start
    }

    /// Its last point, counter-clockwise.
    pub fn last(&self) -> DVec2 {
        self.centre + self.radius() * self.end
    }

    /// The angle of its first point.
    pub fn start_angle(&self) -> f64 {
        self.start.y.atan2(self.start.x)
    }

    /// The angle it turns through, counter-clockwise, in `(0, 2π]`.
    pub fn sweep(&self) -> f64 {
        let tau = std::f64::consts::TAU;
        if self.span() == Span::Full {
            return tau;
        }
        let a = self.end.y.atan2(self.end.x) - self.start_angle();
        if a <= 0.0 { a + tau } else { a }
    }

    /// Whether the direction `u` (from the centre, any length) lies within
    /// the arc's angular range.
    #[inline(always)]
    fn spans(&self, u: DVec2) -> bool {
        match self.span() {
            Span::Narrow => cross(self.start, u) >= 0.0 && cross(u, self.end) >= 0.0,
            Span::Wide => !(cross(self.end, u) > 0.0 && cross(u, self.start) > 0.0),
            Span::Full => true,
        }
    }

    /// Whether a disc of radius `r` at `p` overlaps the arc: closer to it
    /// than `r` (squared distances only: no root on the fast path).
    #[inline(always)]
    pub fn overlaps(&self, p: DVec2, r: f64) -> bool {
        let d = p - self.centre;
        if self.spans(d) {
            let d2 = d.length_squared();
            let radius = self.radius();
            let (outer, inner) = (radius + r, radius - r);
            d2 < outer * outer && (inner < 0.0 || d2 > inner * inner)
        } else {
            (p - self.first()).length_squared() < r * r
                || (p - self.last()).length_squared() < r * r
        }
    }

    /// The distance from `p` and the unit normal from the arc toward `p`.
    pub fn surface(&self, p: DVec2) -> Surface {
        self.contact(p).0
    }

    /// [`Arc::surface`], and where on the arc the nearest point is (in the
    /// direction its path was given).
    pub fn contact(&self, p: DVec2) -> (Surface, Foot) {
        let d = p - self.centre;
        if self.spans(d) {
            let len = d.length();
            let radial = if len > 0.0 { d / len } else { self.start };
            let gap = len - self.radius();
            let surface = Surface {
                distance: gap.abs(),
                normal: if gap < 0.0 { -radial } else { radial },
            };
            return (surface, Foot::Inside);
        }
        let (a, b) = (self.first(), self.last());
        let (q, first) = if (p - a).length_squared() <= (p - b).length_squared() {
            (a, true)
        } else {
            (b, false)
        };
        let away = p - q;
        let len = away.length();
        let surface = Surface {
            distance: len,
            normal: if len > 0.0 {
                away / len
            } else {
                (q - self.centre).normalize_or(DVec2::Y)
            },
        };
        let foot = if first != self.clockwise() {
            Foot::Start
        } else {
            Foot::End
        };
        (surface, foot)
    }

    /// A box holding the arc: its end points and the extreme points of the
    /// circle that it passes.
    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::new(self.first(), self.last());
        for axis in [DVec2::X, DVec2::Y, -DVec2::X, -DVec2::Y] {
            if self.spans(axis) {
                let q = self.centre + self.radius() * axis;
                b = b.union(Aabb::new(q, q));
            }
        }
        b
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI, TAU};

    /// The distance to an arc by sampling it densely.
    fn sampled(arc: &Arc, p: DVec2) -> f64 {
        let (a0, sweep) = (arc.start_angle(), arc.sweep());
        (0..=20_000)
            .map(|k| {
                let a = a0 + sweep * k as f64 / 20_000.0;
                (p - (arc.centre + arc.radius() * DVec2::new(a.cos(), a.sin()))).length()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn distance_and_overlap_agree_with_a_sampled_arc() {
        let arcs = [
            Arc::new(DVec2::new(1.0, -2.0), 3.0, 0.3, 1.2),
            Arc::new(DVec2::new(1.0, -2.0), 3.0, 0.3, -1.2),
            Arc::new(DVec2::ZERO, 2.0, -2.0, 4.5),
            Arc::new(DVec2::ZERO, 0.4, 1.0, PI),
            Arc::new(DVec2::ZERO, 2.0, 0.0, TAU),
        ];
        let mut rng = crate::rng::stream(31, 0);
        let mut u = || crate::rng::uniform(&mut rng);
        for arc in arcs {
            for _ in 0..3000 {
                let p = arc.centre + DVec2::new(10.0 * u() - 5.0, 10.0 * u() - 5.0);
                let exact = arc.surface(p).distance;
                assert!((exact - sampled(&arc, p)).abs() < 2e-3, "{arc:?} at {p}");
                let r = 0.05 + u();
                if (exact - r).abs() > 1e-9 {
                    assert_eq!(arc.overlaps(p, r), exact < r, "{arc:?} at {p}, r {r}");
                }
                // the normal points from the arc's nearest point to p
                let s = arc.surface(p);
                let q = p - s.normal * s.distance;
                assert!((sampled(&arc, q)).abs() < 2e-3, "{arc:?}: foot {q} of {p}");
            }
        }
    }

    #[test]
    fn end_points_sweep_and_bounds() {
        let arc = Arc::new(DVec2::new(2.0, 0.0), 1.0, FRAC_PI_2, -FRAC_PI_2);
        // clockwise from the top to the right: counter-clockwise from the right
        assert!((arc.first() - DVec2::new(3.0, 0.0)).length() < 1e-12);
        assert!((arc.last() - DVec2::new(2.0, 1.0)).length() < 1e-12);
        assert!((arc.sweep() - FRAC_PI_2).abs() < 1e-12);
        let b = arc.bounds();
        assert!((b.min - DVec2::new(2.0, 0.0)).length() < 1e-12);
        assert!((b.max - DVec2::new(3.0, 1.0)).length() < 1e-12);
        let ring = Arc::new(DVec2::ZERO, 2.0, 0.0, TAU);
        assert_eq!(ring.sweep(), TAU);
        assert!((ring.bounds().max - DVec2::splat(2.0)).length() < 1e-12);
    }
}
