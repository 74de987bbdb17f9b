//! Geometric primitives that boundaries are made of.
//!
//! A boundary that can describe its surface as [`Primitive`]s — straight
//! segments, circular arcs and solid discs — gets the fast path: the scene
//! stores the primitives in a flat list, finds which ones can touch each
//! grid cell once, and the overlap test and the contact force evaluate them
//! inline. Others are evaluated through [`crate::Boundary::surface`].
//! A [`Path`] (points joined by segments and arcs, as a scenario file
//! writes it) builds primitives.

mod arc;
mod path;
mod segment;

pub use arc::Arc;
pub use path::{Path, PathStep, Xy};
pub use segment::Segment;

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// An axis-aligned box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Aabb {
    /// Lower-left corner.
    pub min: DVec2,
    /// Upper-right corner.
    pub max: DVec2,
}

impl Aabb {
    /// The box spanned by two corners, in any order.
    pub fn new(a: DVec2, b: DVec2) -> Self {
        Self {
            min: a.min(b),
            max: a.max(b),
        }
    }

    /// The smallest box holding both.
    pub fn union(self, other: Aabb) -> Aabb {
        Aabb {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
        }
    }

    /// The box grown by `margin` on every side.
    pub fn expand(self, margin: f64) -> Aabb {
        Aabb {
            min: self.min - DVec2::splat(margin),
            max: self.max + DVec2::splat(margin),
        }
    }

    /// Width and height.
    pub fn size(&self) -> DVec2 {
        self.max - self.min
    }

    /// `p` brought into the box as a periodic one: moved by one width or
    /// height where it is outside (a step never takes it further).
    #[inline(always)]
    pub fn wrap(&self, mut p: DVec2) -> DVec2 {
        let size = self.size();
        if p.x < self.min.x {
            p.x += size.x;
        } else if p.x >= self.max.x {
            p.x -= size.x;
        }
        if p.y < self.min.y {
            p.y += size.y;
        } else if p.y >= self.max.y {
            p.y -= size.y;
        }
        p
    }

    /// Whether `p` lies inside or on the box.
    pub fn contains(&self, p: DVec2) -> bool {
        p.cmpge(self.min).all() && p.cmple(self.max).all()
    }

    /// Euclidean distance from `p` to the box (0 inside).
    pub fn distance(&self, p: DVec2) -> f64 {
        let d = (self.min - p).max(p - self.max).max(DVec2::ZERO);
        d.length()
    }
}

/// Distance from a point to a surface, with the direction away from it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Surface {
    /// Signed distance from the point to the surface: positive on the free
    /// side, negative inside a solid object (a disc obstacle).
    pub distance: f64,
    /// Unit vector at the closest surface point, pointing toward the point
    /// (the direction a contact force pushes a disc).
    pub normal: DVec2,
}

impl Surface {
    /// No surface at all: infinitely far.
    pub const FAR: Surface = Surface {
        distance: f64::INFINITY,
        normal: DVec2::Y,
    };

    /// The nearer of two surfaces.
    pub fn nearer(self, other: Surface) -> Surface {
        if other.distance < self.distance {
            other
        } else {
            self
        }
    }
}

/// Where on a piece its point nearest to a disc lies, in the direction the
/// piece's path runs: at its start, at its end, or in between.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Foot {
    /// The first point.
    Start,
    /// Strictly between the ends (a face contact; always for a solid disc).
    Inside,
    /// The last point.
    End,
}

/// A built-in surface piece.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Primitive {
    /// A wall segment (unsigned distance).
    Segment(Segment),
    /// A fixed solid disc (signed distance `|p - centre| - radius`).
    Disc {
        /// Centre.
        centre: DVec2,
        /// Radius.
        radius: f64,
    },
    /// A curved wall: a circular arc (unsigned distance).
    Arc(Arc),
}

impl Primitive {
    /// A wall segment from `a` to `b`.
    pub fn segment(a: DVec2, b: DVec2) -> Self {
        Primitive::Segment(Segment::new(a, b))
    }

    /// A wall along the circle of `radius` around `centre`, from the angle
    /// `start` through `sweep` radians (positive: counter-clockwise).
    pub fn arc(centre: DVec2, radius: f64, start: f64, sweep: f64) -> Self {
        Primitive::Arc(Arc::new(centre, radius, start, sweep))
    }

    /// A fixed disc of the given diameter.
    pub fn disc(centre: DVec2, diameter: f64) -> Self {
        Primitive::Disc {
            centre,
            radius: 0.5 * diameter,
        }
    }

    /// Whether a disc of radius `r` centred at `p` overlaps this piece:
    /// distance from `p` to the surface `< r` (SPEC §1).
    #[inline(always)]
    pub fn overlaps(&self, p: DVec2, r: f64) -> bool {
        match self {
            Primitive::Segment(s) => s.distance_squared(p) < r * r,
            Primitive::Disc { centre, radius } => {
                let s = radius + r;
                (p - *centre).length_squared() < s * s
            }
            Primitive::Arc(arc) => arc.overlaps(p, r),
        }
    }

    /// Signed distance from `p` and the normal toward `p`.
    #[inline]
    pub fn surface(&self, p: DVec2) -> Surface {
        match self {
            Primitive::Segment(s) => {
                let d = p - s.closest(p);
                let len = d.length();
                let normal = if len > 0.0 {
                    d / len
                } else {
                    s.ab.perp().normalize_or(DVec2::Y)
                };
                Surface {
                    distance: len,
                    normal,
                }
            }
            Primitive::Disc { centre, radius } => {
                let d = p - *centre;
                let len = d.length();
                let normal = if len > 0.0 { d / len } else { DVec2::Y };
                Surface {
                    distance: len - radius,
                    normal,
                }
            }
            Primitive::Arc(arc) => arc.surface(p),
        }
    }

    /// [`Primitive::surface`], and where the nearest point is: contacts at
    /// the joint of two pieces of one path are counted once
    /// ([`crate::Scene::contacts`]).
    #[inline]
    pub fn contact(&self, p: DVec2) -> (Surface, Foot) {
        match self {
            Primitive::Segment(s) => {
                let (q, foot) = s.foot(p);
                let d = p - q;
                let len = d.length();
                let normal = if len > 0.0 {
                    d / len
                } else {
                    s.ab.perp().normalize_or(DVec2::Y)
                };
                let surface = Surface {
                    distance: len,
                    normal,
                };
                (surface, foot)
            }
            Primitive::Arc(arc) => arc.contact(p),
            Primitive::Disc { .. } => (self.surface(p), Foot::Inside),
        }
    }

    /// Where the piece's path starts and ends (`None` for a solid disc).
    pub fn path_ends(&self) -> Option<(DVec2, DVec2)> {
        match self {
            Primitive::Segment(s) => Some((s.a, s.b)),
            Primitive::Arc(arc) => Some(arc.path_ends()),
            Primitive::Disc { .. } => None,
        }
    }

    /// Points along the piece, no further than `step` apart on a curve, to
    /// draw it (a disc's outline is closed: the first point comes again).
    pub fn polyline(&self, step: f64) -> Vec<DVec2> {
        match self {
            Primitive::Segment(s) => vec![s.a, s.b],
            Primitive::Disc { centre, radius } => {
                circle_points(*centre, *radius, 0.0, std::f64::consts::TAU, step)
            }
            Primitive::Arc(arc) => circle_points(
                arc.centre,
                arc.radius(),
                arc.start_angle(),
                arc.sweep(),
                step,
            ),
        }
    }

    /// A box holding the piece.
    pub fn bounds(&self) -> Aabb {
        match self {
            Primitive::Segment(s) => Aabb::new(s.a, s.b),
            Primitive::Disc { centre, radius } => Aabb {
                min: *centre - DVec2::splat(*radius),
                max: *centre + DVec2::splat(*radius),
            },
            Primitive::Arc(arc) => arc.bounds(),
        }
    }

    /// A lower bound of the distance from this piece to any point of `area`
    /// (used to decide which grid cells can see it).
    pub fn distance_to_box(&self, area: &Aabb) -> f64 {
        let centre = 0.5 * (area.min + area.max);
        let half_diagonal = 0.5 * area.size().length();
        // signed: a cell inside a solid disc is as near as can be
        (self.surface(centre).distance - half_diagonal).max(0.0)
    }
}

/// Points on the circle of `radius` around `centre` from angle `start`
/// through `sweep` (signed, radians), at most `step` apart (and at least 8
/// pieces per turn).
pub(crate) fn circle_points(
    centre: DVec2,
    radius: f64,
    start: f64,
    sweep: f64,
    step: f64,
) -> Vec<DVec2> {
    let length = (sweep * radius).abs();
    let pieces = (length / step.max(1e-9))
        .max(8.0 * sweep.abs() / std::f64::consts::TAU)
        .ceil()
        .clamp(1.0, 4096.0) as usize;
    (0..=pieces)
        .map(|k| {
            let a = start + sweep * k as f64 / pieces as f64;
            centre + radius * DVec2::new(a.cos(), a.sin())
        })
        .collect()
}

/// The nearest surface among several primitives.
pub fn nearest_surface(pieces: &[Primitive], p: DVec2) -> Surface {
    pieces
        .iter()
        .fold(Surface::FAR, |best, piece| best.nearer(piece.surface(p)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_distance_uses_the_end_points() {
        let s = Segment::new(DVec2::new(0.0, 0.0), DVec2::new(1.0, 0.0));
        assert_eq!(s.distance_squared(DVec2::new(0.5, 2.0)), 4.0);
        // beyond the end: distance to the end point, not to the line
        assert!((s.distance_squared(DVec2::new(4.0, 4.0)) - 25.0).abs() < 1e-12);
        assert!((s.distance_squared(DVec2::new(-3.0, 0.0)) - 9.0).abs() < 1e-12);
    }

    #[test]
    fn disc_distance_is_signed() {
        let d = Primitive::disc(DVec2::ZERO, 2.0);
        assert_eq!(d.surface(DVec2::new(3.0, 0.0)).distance, 2.0);
        assert_eq!(d.surface(DVec2::new(0.5, 0.0)).distance, -0.5);
        assert!(d.overlaps(DVec2::new(1.4, 0.0), 0.5));
        assert!(!d.overlaps(DVec2::new(1.5, 0.0), 0.5));
    }

    #[test]
    fn box_distance_bounds_the_true_distance() {
        let s = Primitive::segment(DVec2::new(0.0, 0.0), DVec2::new(0.0, 10.0));
        let cell = Aabb::new(DVec2::new(2.0, 2.0), DVec2::new(3.0, 3.0));
        let lower = s.distance_to_box(&cell);
        assert!(lower <= 2.0 && lower > 1.0);
    }
}
