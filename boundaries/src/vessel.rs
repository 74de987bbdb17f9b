//! A container of any outline: two side walls of segments and arcs.

use discflow_core::geometry::{Path, nearest_surface};
use discflow_core::{
    Aabb, Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface,
    inventory,
};
use serde::{Deserialize, Serialize};

/// A container whose two side walls are paths of straight segments and
/// circular arcs, each from its edge of the orifice up to the top: a silo
/// with a flat bottom, an asymmetric hopper, a funnel with a vertical neck
/// or rounded shoulders. The interior is what lies between the two walls,
/// above the exit line and below the top border (the lower of the two top
/// ends); the orifice is the gap between the walls' first points, and
/// particles leave below `exit` (default: the lower of those two points).
/// Reinjection (`TopWindow`) comes in centred between the top ends.
///
/// ```toml
/// [[boundaries]]
/// type = "Vessel"
/// left = [[-3.0, 0.0], [-30.0, 0.0], [-30.0, 60.0]]   # a flat-bottomed silo
/// right = [[3.0, 0.0], [30.0, 0.0], [30.0, 60.0]]
/// exit = 0.0     # optional: the lower orifice edge
/// guard = 20.0   # optional: vertical guard walls above the top ends (MD)
/// ```
///
/// A path is a list of points `[x, y]` joined by segments; an entry
/// `{ centre = [x, y], angle = a }` is an arc around `centre` from the
/// current point, turning by `a` radians (positive: counter-clockwise).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Vessel {
    /// The left wall, from the left edge of the orifice to the top.
    pub left: Path,
    /// The right wall, from the right edge of the orifice to the top.
    pub right: Path,
    /// Height of the exit line; default the lower orifice edge.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exit: Option<f64>,
    /// Height of vertical guard walls above each top end (molecular
    /// dynamics: they keep reinjected discs from being fired over the rim,
    /// SPEC §3); `inf` for walls without end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guard: Option<f64>,
}

/// The ends of a vessel's walls.
struct Ends {
    bottom_left: DVec2,
    bottom_right: DVec2,
    top_left: DVec2,
    top_right: DVec2,
}

impl Vessel {
    /// A vessel with straight walls through the given points.
    pub fn polylines(left: &[DVec2], right: &[DVec2], exit: f64, guard: Option<f64>) -> Self {
        Self {
            left: Path::polyline(left),
            right: Path::polyline(right),
            exit: Some(exit),
            guard,
        }
    }

    fn ends(&self) -> Option<Ends> {
        Some(Ends {
            bottom_left: self.left.start()?,
            bottom_right: self.right.start()?,
            top_left: self.left.end()?,
            top_right: self.right.end()?,
        })
    }

    /// The exit line: `exit`, or the lower orifice edge.
    pub fn exit_height(&self) -> f64 {
        self.exit.unwrap_or_else(|| {
            self.ends()
                .map_or(0.0, |e| e.bottom_left.y.min(e.bottom_right.y))
        })
    }

    /// The top border: the lower of the two top ends.
    pub fn top(&self) -> f64 {
        self.ends().map_or(0.0, |e| e.top_left.y.min(e.top_right.y))
    }

    /// The walls, the guard walls last.
    pub fn walls(&self) -> Vec<Primitive> {
        let mut walls = self.left.primitives(false).unwrap_or_default();
        walls.extend(self.right.primitives(false).unwrap_or_default());
        if let (Some(g), Some(e)) = (self.guard, self.ends()) {
            walls.extend(guard_walls(e.top_left, e.top_right, g));
        }
        walls
    }

    /// The interior's outline: up the left wall reversed, across the
    /// orifice, up the right wall (arcs as fine polylines).
    fn outline_polygon(&self) -> Vec<DVec2> {
        let mut poly: Vec<DVec2> = self.left.points(0.05);
        poly.reverse();
        poly.extend(self.right.points(0.05));
        poly
    }
}

/// Vertical guard walls of height `height` (`inf`: without end) above two
/// top ends.
pub(crate) fn guard_walls(left: DVec2, right: DVec2, height: f64) -> [Primitive; 2] {
    // "without end": far beyond any flight under gravity
    let h = height.min(1e9);
    [
        Primitive::segment(left, DVec2::new(left.x, left.y + h)),
        Primitive::segment(right, DVec2::new(right.x, right.y + h)),
    ]
}

/// Whether `p` lies inside the polygon (even-odd rule).
fn inside(poly: &[DVec2], p: DVec2) -> bool {
    let mut inside = false;
    let n = poly.len();
    for k in 0..n {
        let (a, b) = (poly[k], poly[(k + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y) {
            inside = !inside;
        }
    }
    inside
}

/// What a container tells the system, from its wall ends and exit line.
pub(crate) fn container_of(top_left: DVec2, top_right: DVec2, exit: f64, walls: Aabb) -> Container {
    let top = top_left.y.min(top_right.y);
    Container {
        top,
        top_width: top_right.x - top_left.x,
        centre_x: 0.5 * (top_left.x + top_right.x),
        exit: Some(exit),
        region: Aabb::new(DVec2::new(walls.min.x, exit), DVec2::new(walls.max.x, top)),
    }
}

/// The box of the walls without their guards.
fn walls_box(left: &Path, right: &Path) -> Option<Aabb> {
    left.primitives(false)
        .ok()?
        .iter()
        .chain(right.primitives(false).ok()?.iter())
        .map(Primitive::bounds)
        .reduce(Aabb::union)
}

#[typetag::serde]
impl Boundary for Vessel {
    fn surface(&self, p: DVec2) -> Surface {
        nearest_surface(&self.walls(), p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(self.walls())
    }

    fn bounds(&self) -> Option<Aabb> {
        // guard walls above the top do not grow the grid (discs up there
        // are rare; the grid clamps them exactly)
        walls_box(&self.left, &self.right)
    }

    fn contains(&self, p: DVec2) -> bool {
        p.y >= self.exit_height() && p.y <= self.top() && inside(&self.outline_polygon(), p)
    }

    fn container(&self) -> Option<Container> {
        let e = self.ends()?;
        Some(container_of(
            e.top_left,
            e.top_right,
            self.exit_height(),
            walls_box(&self.left, &self.right)?,
        ))
    }

    fn validate(&self) -> Result<(), FieldError> {
        self.left.primitives(false).map_err(|e| e.within("left"))?;
        self.right
            .primitives(false)
            .map_err(|e| e.within("right"))?;
        let Some(e) = self.ends() else {
            return Err(FieldError::new("left", "expected a path of points"));
        };
        if e.bottom_left.x >= e.bottom_right.x {
            return Err(FieldError::new(
                "right",
                format!(
                    "the orifice, from the first point of `left` ({}, {}) to the first point of `right` ({}, {}), must be wider than zero: the left wall starts left of the right one",
                    e.bottom_left.x, e.bottom_left.y, e.bottom_right.x, e.bottom_right.y
                ),
            ));
        }
        if e.top_left.x >= e.top_right.x {
            return Err(FieldError::new(
                "right",
                "the left wall must end left of the right one: each wall runs from the orifice up to the top",
            ));
        }
        let exit = self.exit_height();
        if let Some(x) = self.exit
            && !(x.is_finite() && x < self.top())
        {
            return Err(FieldError::new(
                "exit",
                format!(
                    "expected a height below the top border {}, got {x}",
                    self.top()
                ),
            ));
        }
        if self.top() <= exit {
            return Err(FieldError::new(
                "left",
                format!(
                    "the walls must rise above the exit line {exit}: their top ends are at {} and {}",
                    e.top_left.y, e.top_right.y
                ),
            ));
        }
        if let Some(g) = self.guard
            && (g.is_nan() || g <= 0.0)
        {
            return Err(FieldError::new(
                "guard",
                format!("expected a height > 0 (or inf), got {g}"),
            ));
        }
        Ok(())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "Vessel",
        summary: "container of any outline: left and right walls of segments and arcs, from the orifice up to the top",
        example: "type = \"Vessel\"\nleft = [[-3.0, 0.0], [-30.0, 0.0], [-30.0, 60.0]]\nright = [[3.0, 0.0], [30.0, 0.0], [30.0, 60.0]]\nexit = 0.0     # optional: default the lower orifice edge\nguard = 20.0   # optional: guard walls above the top (MD)",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn silo() -> Vessel {
        Vessel::polylines(
            &[
                DVec2::new(-3.0, 0.0),
                DVec2::new(-30.0, 0.0),
                DVec2::new(-30.0, 60.0),
            ],
            &[
                DVec2::new(3.0, 0.0),
                DVec2::new(30.0, 0.0),
                DVec2::new(30.0, 60.0),
            ],
            0.0,
            None,
        )
    }

    #[test]
    fn a_silo_contains_its_interior_only() {
        let s = silo();
        assert!(s.contains(DVec2::new(0.0, 30.0)));
        assert!(s.contains(DVec2::new(-29.0, 0.5)));
        assert!(!s.contains(DVec2::new(-31.0, 30.0)));
        assert!(!s.contains(DVec2::new(0.0, 61.0)));
        assert!(!s.contains(DVec2::new(0.0, -0.5)));
        let c = s.container().unwrap();
        assert_eq!(
            (c.top, c.top_width, c.centre_x, c.exit),
            (60.0, 60.0, 0.0, Some(0.0))
        );
        assert!(s.validate().is_ok());
    }

    #[test]
    fn walls_that_cross_are_refused() {
        let mut s = silo();
        std::mem::swap(&mut s.left, &mut s.right);
        let e = s.validate().unwrap_err();
        assert_eq!(e.field, "right");
        assert!(
            e.message
                .starts_with("the orifice, from the first point of `left` (3, 0)"),
            "{e}"
        );
    }
}
