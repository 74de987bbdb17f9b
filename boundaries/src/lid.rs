//! A damped lid (SPEC §3, the `J_i` runs).

use discflow_core::error::{finite, positive};
use discflow_core::{
    Boundary, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface, inventory,
};
use serde::{Deserialize, Serialize};

/// A horizontal wall at `height` spanning `width` (centred on `x`), whose
/// contacts are damped `damping` times more than other walls (paper:
/// `b_lid = 50 b`). It closes the top of the cut hopper in the MD `J_i`
/// runs, where reinjected discs land from above.
///
/// ```toml
/// [[boundaries]]
/// type = "Lid"
/// height = 83.0
/// width = 83.0
/// damping = 50.0   # optional
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lid {
    /// Height of the lid.
    pub height: f64,
    /// Its width.
    pub width: f64,
    /// Horizontal centre (default 0).
    #[serde(default)]
    pub x: f64,
    /// Factor on the contact damping.
    #[serde(default = "fifty")]
    pub damping: f64,
}

fn fifty() -> f64 {
    50.0
}

impl Lid {
    fn segment(&self) -> Primitive {
        let h = 0.5 * self.width;
        Primitive::segment(
            DVec2::new(self.x - h, self.height),
            DVec2::new(self.x + h, self.height),
        )
    }
}

#[typetag::serde]
impl Boundary for Lid {
    fn surface(&self, p: DVec2) -> Surface {
        self.segment().surface(p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(vec![self.segment()])
    }

    fn contains(&self, p: DVec2) -> bool {
        p.y <= self.height
    }

    fn damping(&self) -> f64 {
        self.damping
    }

    fn validate(&self) -> Result<(), FieldError> {
        finite("height", self.height)?;
        positive("width", self.width)?;
        finite("x", self.x)?;
        positive("damping", self.damping)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "Lid",
        summary: "horizontal wall at height with contact damping x damping (paper: 50), closing the top in MD J_i runs",
        example: "type = \"Lid\"\nheight = 83.0\nwidth = 83.0\nx = 0.0          # optional\ndamping = 50.0   # optional",
    }
}
