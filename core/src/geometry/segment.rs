//! Straight wall pieces.

use glam::DVec2;

/// A line segment from `a` to `b`. Distance is to the segment, so a point
/// beyond an end sees that end point, not the infinite line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First end.
    pub a: DVec2,
    /// Second end.
    pub b: DVec2,
    pub(super) ab: DVec2,
    inv_len2: f64,
}

impl Segment {
    /// The segment between two points (which must differ).
    pub fn new(a: DVec2, b: DVec2) -> Self {
        let ab = b - a;
        let len2 = ab.length_squared();
        Self {
            a,
            b,
            ab,
            inv_len2: if len2 > 0.0 { 1.0 / len2 } else { 0.0 },
        }
    }

    /// The point of the segment closest to `p`.
    #[inline]
    pub fn closest(&self, p: DVec2) -> DVec2 {
        let t = ((p - self.a).dot(self.ab) * self.inv_len2).clamp(0.0, 1.0);
        self.a + self.ab * t
    }

    /// The point of the segment closest to `p`, and where it is.
    #[inline]
    pub fn foot(&self, p: DVec2) -> (DVec2, super::Foot) {
        let t = (p - self.a).dot(self.ab) * self.inv_len2;
        if t <= 0.0 {
            (self.a, super::Foot::Start)
        } else if t >= 1.0 {
            (self.a + self.ab, super::Foot::End)
        } else {
            (self.a + self.ab * t, super::Foot::Inside)
        }
    }

    /// Squared distance from `p` to the segment.
    #[inline]
    pub fn distance_squared(&self, p: DVec2) -> f64 {
        (p - self.closest(p)).length_squared()
    }
}
