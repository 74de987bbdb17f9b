//! The symmetric hopper of SPEC §1: the paper's shorthand for a [`Vessel`]
//! with two straight walls.

use discflow_core::error::{finite, positive};
use discflow_core::{
    Aabb, Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface,
    inventory,
};
use serde::{Deserialize, Serialize};

use crate::Vessel;

/// A symmetric hopper with its orifice centred at the origin.
///
/// Height `L = height`, top width `W`, orifice width `w` and the walls'
/// angle θ from the vertical are tied by `w = W − 2 L tan θ`: give any two
/// of `angle`, `orifice` and `top_width` (with only `angle` or only
/// `orifice`, `W = L`). Paper: `L = 83`, θ = 0.4325, so `w ≈ 6.366`. The
/// walls are the segments `(−w/2, 0)–(−W/2, L)` and `(w/2, 0)–(W/2, L)`; the
/// top border `y = L` is open. Particles leave below `y = 0`. Sweeping
/// `orifice` with `angle` fixed varies the orifice at a constant wall angle
/// (the top widens with it).
///
/// With `cut = H` it is the **cut hopper** used to measure `J_i`: the same
/// walls but only for `y ≥ H`, and particles leave below `y = H`.
///
/// ```toml
/// [[boundaries]]
/// type = "Hopper"
/// height = 83.0
/// angle = 0.4325      # or: orifice = 6.366
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hopper {
    /// Height `L` (units of d).
    pub height: f64,
    /// Wall angle θ from the vertical, radians.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub angle: Option<f64>,
    /// Orifice width `w`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub orifice: Option<f64>,
    /// Width of the top border `W`; default: the height, unless both the
    /// angle and the orifice are given.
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

/// A hopper's three widths, resolved from the two given.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Shape {
    top_width: f64,
    orifice: f64,
    /// `tan θ`: the walls' run per unit of height.
    slope: f64,
}

impl Hopper {
    /// The paper's hopper: `L = 83`, θ = 0.4325.
    pub fn paper() -> Self {
        Self {
            height: 83.0,
            angle: Some(0.4325),
            orifice: None,
            top_width: None,
            cut: None,
            guard: None,
        }
    }

    /// The widths, from whichever two of angle, orifice and top width are
    /// given (the top width defaults to the height).
    fn shape(&self) -> Shape {
        let l = self.height;
        match (self.angle, self.orifice) {
            (Some(a), Some(w)) => {
                let slope = a.tan();
                Shape {
                    top_width: self.top_width.unwrap_or(w + 2.0 * l * slope),
                    orifice: w,
                    slope,
                }
            }
            (Some(a), None) => {
                let top_width = self.top_width.unwrap_or(l);
                Shape {
                    top_width,
                    orifice: top_width - 2.0 * l * a.tan(),
                    slope: a.tan(),
                }
            }
            (None, w) => {
                let top_width = self.top_width.unwrap_or(l);
                let w = w.unwrap_or(top_width);
                Shape {
                    top_width,
                    orifice: w,
                    slope: (top_width - w) / (2.0 * l),
                }
            }
        }
    }

    /// Width of the top border `W`.
    pub fn top_width(&self) -> f64 {
        self.shape().top_width
    }

    /// Orifice width `w = W − 2 L tan θ`.
    pub fn orifice_width(&self) -> f64 {
        self.shape().orifice
    }

    /// Height of the exit line: 0, or the cut.
    pub fn exit_height(&self) -> f64 {
        self.cut.unwrap_or(0.0)
    }

    /// Half-width of the interior at height `y`.
    pub fn half_width_at(&self, y: f64) -> f64 {
        let s = self.shape();
        0.5 * s.orifice + y * s.slope
    }

    /// The hopper as the vessel it is shorthand for: each wall from the
    /// exit line (the orifice, or the cut) up to the top border.
    pub fn vessel(&self) -> Vessel {
        let y0 = self.exit_height();
        let x0 = self.half_width_at(y0);
        let (l, w) = (self.height, 0.5 * self.top_width());
        Vessel::polylines(
            &[DVec2::new(-x0, y0), DVec2::new(-w, l)],
            &[DVec2::new(x0, y0), DVec2::new(w, l)],
            y0,
            self.guard,
        )
    }

    fn check_widths(&self) -> Result<(), FieldError> {
        let given = [self.angle, self.orifice, self.top_width]
            .iter()
            .filter(|x| x.is_some())
            .count();
        if given == 3 {
            return Err(FieldError::new(
                "top_width",
                "give two of `angle`, `orifice` and `top_width` (they fix the third), not all three",
            ));
        }
        if self.angle.is_none() && self.orifice.is_none() {
            return Err(FieldError::new(
                "angle",
                "expected `angle` (radians from the vertical) or `orifice` (the orifice width)",
            ));
        }
        if let Some(a) = self.angle {
            finite("angle", a)?;
            if !(0.0..std::f64::consts::FRAC_PI_2).contains(&a) {
                return Err(FieldError::new(
                    "angle",
                    format!("expected an angle in radians from the vertical in [0, pi/2), got {a}"),
                ));
            }
        }
        let s = self.shape();
        match self.orifice {
            None if s.orifice <= 0.0 => {
                let max = (0.5 * s.top_width / self.height).atan();
                Err(FieldError::new(
                    "angle",
                    format!(
                        "{} closes the hopper: the orifice width W - 2 L tan(angle) is {:.3}; \
                         expected an angle below {max:.4}",
                        self.angle.unwrap_or_default(),
                        s.orifice
                    ),
                ))
            }
            None => Ok(()),
            Some(w) => {
                positive("orifice", w)?;
                if w > s.top_width {
                    return Err(FieldError::new(
                        "orifice",
                        format!(
                            "{w} is wider than the top border ({}): the walls would lean outward",
                            s.top_width
                        ),
                    ));
                }
                Ok(())
            }
        }
    }
}

#[typetag::serde]
impl Boundary for Hopper {
    fn surface(&self, p: DVec2) -> Surface {
        self.vessel().surface(p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        self.vessel().primitives()
    }

    fn bounds(&self) -> Option<Aabb> {
        self.vessel().bounds()
    }

    fn contains(&self, p: DVec2) -> bool {
        p.y >= self.exit_height() && p.y <= self.height && p.x.abs() <= self.half_width_at(p.y)
    }

    fn container(&self) -> Option<Container> {
        self.vessel().container()
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("height", self.height)?;
        if let Some(w) = self.top_width {
            positive("top_width", w)?;
        }
        self.check_widths()?;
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
        summary: "symmetric hopper, orifice at the origin (any two of angle, orifice, top_width); `cut = H` keeps the walls above H and exits there (J_i)",
        example: "type = \"Hopper\"\nheight = 83.0\nangle = 0.4325     # or orifice = 6.366 (any two of angle, orifice, top_width)\ntop_width = 83.0   # optional, default: height\ncut = 13.5         # optional: cut hopper\nguard = 20.0       # optional: guard walls above the top (MD)",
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
    fn any_two_widths_give_the_same_hopper() {
        let paper = Hopper::paper();
        let w = paper.orifice_width();
        let by_orifice = Hopper {
            angle: None,
            orifice: Some(w),
            ..paper
        };
        assert!((by_orifice.half_width_at(40.0) - paper.half_width_at(40.0)).abs() < 1e-12);
        let by_angle_and_orifice = Hopper {
            orifice: Some(w),
            ..paper
        };
        assert!((by_angle_and_orifice.top_width() - 83.0).abs() < 1e-12);
        let all = Hopper {
            orifice: Some(w),
            top_width: Some(83.0),
            ..paper
        };
        assert_eq!(all.validate().unwrap_err().field, "top_width");
        let wide = Hopper {
            angle: None,
            orifice: Some(90.0),
            ..paper
        };
        assert_eq!(
            wide.validate().unwrap_err().to_string(),
            "orifice: 90 is wider than the top border (83): the walls would lean outward"
        );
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
