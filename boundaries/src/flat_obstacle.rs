//! The flat obstacle: three discs side by side.

use discflow_core::error::{finite, positive};
use discflow_core::{
    Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface, inventory,
};
use serde::{Deserialize, Serialize};

/// Three fixed discs of diameter `width/3` centred at `(x − D/3, H)`,
/// `(x, H)`, `(x + D/3, H)` with `D = width`, `H = height` (SPEC §1): a
/// nearly flat obstacle as wide as the round one.
///
/// ```toml
/// [[boundaries]]
/// type = "FlatObstacle"
/// width = 9.296
/// height = 13.5
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlatObstacle {
    /// Overall width `D`.
    pub width: f64,
    /// Height `H` of the centres above the orifice.
    pub height: f64,
    /// Horizontal position of the middle disc (default 0).
    #[serde(default)]
    pub x: f64,
}

impl FlatObstacle {
    fn discs(&self) -> [Primitive; 3] {
        let s = self.width / 3.0;
        [-s, 0.0, s].map(|dx| Primitive::disc(DVec2::new(self.x + dx, self.height), s))
    }
}

#[typetag::serde]
impl Boundary for FlatObstacle {
    fn surface(&self, p: DVec2) -> Surface {
        crate::nearest(&self.discs(), p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(self.discs().to_vec())
    }

    fn contains(&self, p: DVec2) -> bool {
        self.surface(p).distance >= 0.0
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("width", self.width)?;
        finite("height", self.height)?;
        finite("x", self.x)
    }

    fn check_fit(
        &self,
        container: Option<(&Container, &dyn Boundary)>,
        smallest: f64,
    ) -> Result<(), FieldError> {
        crate::check_obstacle_fit(&self.discs(), "flat obstacle", container, smallest)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "FlatObstacle",
        summary: "flat obstacle: three fixed discs of diameter width/3 side by side at height",
        example: "type = \"FlatObstacle\"\nwidth = 9.296\nheight = 13.5\nx = 0.0   # optional",
    }
}
