//! The round obstacle.

use discflow_core::error::{finite, positive};
use discflow_core::{
    Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface, inventory,
};
use serde::{Deserialize, Serialize};

/// One fixed disc of diameter `diameter` centred at `(x, height)` (paper:
/// `D = 9.296 d` on the axis, `x = 0`).
///
/// ```toml
/// [[boundaries]]
/// type = "DiscObstacle"
/// diameter = 9.296
/// height = 13.5
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscObstacle {
    /// Diameter `D`.
    pub diameter: f64,
    /// Height `H` of the centre above the orifice.
    pub height: f64,
    /// Horizontal position of the centre (default 0: on the axis).
    #[serde(default)]
    pub x: f64,
}

impl DiscObstacle {
    fn disc(&self) -> Primitive {
        Primitive::disc(DVec2::new(self.x, self.height), self.diameter)
    }
}

#[typetag::serde]
impl Boundary for DiscObstacle {
    fn surface(&self, p: DVec2) -> Surface {
        self.disc().surface(p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(vec![self.disc()])
    }

    fn contains(&self, p: DVec2) -> bool {
        self.disc().surface(p).distance >= 0.0
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("diameter", self.diameter)?;
        finite("height", self.height)?;
        finite("x", self.x)
    }

    fn check_fit(
        &self,
        container: Option<(&Container, &dyn Boundary)>,
        smallest: f64,
    ) -> Result<(), FieldError> {
        crate::check_obstacle_fit(&[self.disc()], "obstacle", container, smallest)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "DiscObstacle",
        summary: "round obstacle: one fixed disc of diameter D at (x, height)",
        example: "type = \"DiscObstacle\"\ndiameter = 9.296\nheight = 13.5\nx = 0.0   # optional",
    }
}
