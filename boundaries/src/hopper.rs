//! The symmetric hopper of SPEC §1.

use discflow_core::error::{finite, positive};
use discflow_core::{
    Aabb, Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface,
    inventory,
};
use serde::{Deserialize, Serialize};

/// A symmetric hopper with its orifice centred at the origin.
///
/// Height `L = height`, top width `W = top_width` (default `L`), walls at
/// `angle` θ from the vertical, so the orifice is `w = W − 2 L tan θ` wide
/// (paper: `L = 83`, θ = 0.4325, `w ≈ 6.366`). The walls are the segments
/// `(−w/2, 0)–(−W/2, L)` and `(w/2, 0)–(W/2, L)`; the top border `y = L` is
/// open. Particles leave below `y = 0`.
///
/// With `cut = H` it is the **cut hopper** used to measure `J_i`: the same
/// walls but only for `y ≥ H`, and particles leave below `y = H`.
///
/// ```toml
/// [[boundaries]]
/// type = "Hopper"
/// height = 83.0
/// angle = 0.4325
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hopper {
    /// Height `L` (units of d).
    pub height: f64,
    /// Wall angle θ from the vertical, radians.
    pub angle: f64,
    /// Width of the top border; default: the height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub top_width: Option<f64>,
    /// Cut height `H`: keep only the walls above it and exit there.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cut: Option<f64>,
    /// Height of vertical guard walls at `x = ±W/2` above the top border
    /// (molecular dynamics: they keep reinjected discs from being fired
    /// over the rim, SPEC §3); `inf` for walls without end.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub guard: Option<f64>,
}

impl Hopper {
    /// The paper's hopper: `L = 83`, θ = 0.4325.
    pub fn paper() -> Self {
        Self {
            height: 83.0,
            angle: 0.4325,
            top_width: None,
            cut: None,
            guard: None,
        }
    }

    /// Width of the top border.
    pub fn top(&self) -> f64 {
        self.top_width.unwrap_or(self.height)
    }

    /// Orifice width `w = W − 2 L tan θ`.
    pub fn orifice_width(&self) -> f64 {
        self.top() - 2.0 * self.height * self.angle.tan()
    }

    /// Height of the exit line: 0, or the cut.
    pub fn exit_height(&self) -> f64 {
        self.cut.unwrap_or(0.0)
    }

    /// Half-width of the interior at height `y`.
    pub fn half_width_at(&self, y: f64) -> f64 {
        0.5 * self.orifice_width() + y * self.angle.tan()
    }

    fn walls(&self) -> Vec<Primitive> {
        let y0 = self.exit_height();
        let x0 = self.half_width_at(y0);
        let (l, w) = (self.height, 0.5 * self.top());
        let mut walls = vec![
            Primitive::segment(DVec2::new(-x0, y0), DVec2::new(-w, l)),
            Primitive::segment(DVec2::new(x0, y0), DVec2::new(w, l)),
        ];
        if let Some(g) = self.guard {
            // "without end": far beyond any flight under gravity
            let top = l + g.min(1e9);
            walls.push(Primitive::segment(DVec2::new(-w, l), DVec2::new(-w, top)));
            walls.push(Primitive::segment(DVec2::new(w, l), DVec2::new(w, top)));
        }
        walls
    }
}

#[typetag::serde]
impl Boundary for Hopper {
    fn surface(&self, p: DVec2) -> Surface {
        crate::nearest(&self.walls(), p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(self.walls())
    }

    fn bounds(&self) -> Option<Aabb> {
        // the walls of the hopper itself: guard walls above it do not grow
        // the grid (discs up there are rare; the grid clamps them exactly)
        let half = 0.5 * self.top();
        Some(Aabb::new(
            DVec2::new(-half, self.exit_height()),
            DVec2::new(half, self.height),
        ))
    }

    fn contains(&self, p: DVec2) -> bool {
        p.y >= self.exit_height() && p.y <= self.height && p.x.abs() <= self.half_width_at(p.y)
    }

    fn container(&self) -> Option<Container> {
        let half = 0.5 * self.top();
        Some(Container {
            top: self.height,
            top_width: self.top(),
            centre_x: 0.0,
            exit: Some(self.exit_height()),
            region: Aabb::new(
                DVec2::new(-half, self.exit_height()),
                DVec2::new(half, self.height),
            ),
        })
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("height", self.height)?;
        finite("angle", self.angle)?;
        if let Some(w) = self.top_width {
            positive("top_width", w)?;
        }
        if !(0.0..std::f64::consts::FRAC_PI_2).contains(&self.angle) {
            return Err(FieldError::new(
                "angle",
                format!(
                    "expected an angle in radians from the vertical in [0, pi/2), got {}",
                    self.angle
                ),
            ));
        }
        let w = self.orifice_width();
        if w <= 0.0 {
            let max = (0.5 * self.top() / self.height).atan();
            return Err(FieldError::new(
                "angle",
                format!(
                    "{} closes the hopper: the orifice width W - 2 L tan(angle) is {w:.3}; \
                     expected an angle below {max:.4}",
                    self.angle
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
        if let Some(h) = self.cut
            && !(h.is_finite() && h >= 0.0 && h < self.height)
        {
            return Err(FieldError::new(
                "cut",
                format!("expected a height in [0, {}), got {h}", self.height),
            ));
        }
        Ok(())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "Hopper",
        summary: "symmetric hopper, orifice at the origin; `cut = H` keeps the walls above H and exits there (J_i)",
        example: "type = \"Hopper\"\nheight = 83.0\nangle = 0.4325\ntop_width = 83.0   # optional, default: height\ncut = 13.5         # optional: cut hopper\nguard = 20.0       # optional: guard walls above the top (MD)",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_orifice_width() {
        let w = Hopper::paper().orifice_width();
        assert!((w - 6.366).abs() < 5e-4, "{w}");
    }

    #[test]
    fn distance_past_the_orifice_edge_is_to_the_end_point() {
        let h = Hopper::paper();
        let edge = DVec2::new(0.5 * h.orifice_width(), 0.0);
        let below = edge + DVec2::new(0.0, -1.0);
        assert!((h.surface(below).distance - 1.0).abs() < 1e-12);
        assert!((h.surface(DVec2::new(0.0, 0.0)).distance - edge.x).abs() < 1e-9);
    }

    #[test]
    fn cut_hopper_walls_start_at_the_cut() {
        let h = Hopper {
            cut: Some(13.5),
            ..Hopper::paper()
        };
        let prims = h.primitives().unwrap();
        let Primitive::Segment(s) = prims[1] else {
            panic!()
        };
        assert_eq!(s.a.y, 13.5);
        assert!((s.a.x - h.half_width_at(13.5)).abs() < 1e-12);
        assert_eq!(h.container().unwrap().exit, Some(13.5));
    }
}
