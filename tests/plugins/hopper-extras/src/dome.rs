//! A curved obstacle: a roof over the orifice.

use discflow_core::error::{finite, positive};
use discflow_core::geometry::nearest_surface;
use discflow_core::{
    Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface, inventory,
};
use serde::{Deserialize, Serialize};

/// A thin curved roof: the arc of the circle of `radius` around
/// `(x, height)` that spans `half_angle` either side of straight up. Built
/// of discflow's arc primitive, it is tested inline in the hot loop, drawn
/// in snapshots, and handled by both models.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dome {
    /// Height of the circle's centre.
    pub height: f64,
    /// Radius of the circle.
    pub radius: f64,
    /// Half the angle the roof spans, radians.
    pub half_angle: f64,
    /// Horizontal position of the centre.
    #[serde(default)]
    pub x: f64,
}

impl Dome {
    fn arc(&self) -> Primitive {
        let up = std::f64::consts::FRAC_PI_2;
        Primitive::arc(
            DVec2::new(self.x, self.height),
            self.radius,
            up - self.half_angle,
            2.0 * self.half_angle,
        )
    }
}

#[typetag::serde]
impl Boundary for Dome {
    fn surface(&self, p: DVec2) -> Surface {
        nearest_surface(&[self.arc()], p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(vec![self.arc()])
    }

    fn validate(&self) -> Result<(), FieldError> {
        finite("height", self.height)?;
        finite("x", self.x)?;
        positive("radius", self.radius)?;
        if !(self.half_angle > 0.0 && self.half_angle < std::f64::consts::PI) {
            return Err(FieldError::new(
                "half_angle",
                format!("expected an angle in (0, pi), got {}", self.half_angle),
            ));
        }
        Ok(())
    }

    fn check_fit(
        &self,
        container: Option<(&Container, &dyn Boundary)>,
        _smallest: f64,
    ) -> Result<(), FieldError> {
        let Some((_, walls)) = container else {
            return Ok(());
        };
        let ends = self.arc().polyline(self.radius);
        match ends.iter().find(|p| !walls.contains(**p)) {
            None => Ok(()),
            Some(p) => Err(FieldError::new(
                "",
                format!(
                    "the dome reaches ({:.3}, {:.3}), outside the container",
                    p.x, p.y
                ),
            )),
        }
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "Dome",
        summary: "example user plugin: a curved roof (an arc) over the orifice",
        example: "type = \"Dome\"\nheight = 8.0\nradius = 4.0\nhalf_angle = 1.0\nx = 0.0   # optional",
    }
}
