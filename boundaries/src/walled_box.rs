//! A box with a floor and two side walls, open at the top.

use discflow_core::error::positive;
use discflow_core::{
    Aabb, Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface,
    inventory,
};
use serde::{Deserialize, Serialize};

/// A floor from `(-width/2, 0)` to `(width/2, 0)` and side walls up to
/// `height`: a closed container (nothing exits). The MD benchmark settles
/// discs in one under gravity.
///
/// ```toml
/// [[boundaries]]
/// type = "WalledBox"
/// width = 83.0
/// height = 60.0
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalledBox {
    /// Width.
    pub width: f64,
    /// Height of the side walls.
    pub height: f64,
}

impl WalledBox {
    fn walls(&self) -> Vec<Primitive> {
        let (w, h) = (0.5 * self.width, self.height);
        vec![
            Primitive::segment(DVec2::new(-w, 0.0), DVec2::new(w, 0.0)),
            Primitive::segment(DVec2::new(-w, 0.0), DVec2::new(-w, h)),
            Primitive::segment(DVec2::new(w, 0.0), DVec2::new(w, h)),
        ]
    }
}

#[typetag::serde]
impl Boundary for WalledBox {
    fn surface(&self, p: DVec2) -> Surface {
        crate::nearest(&self.walls(), p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(self.walls())
    }

    fn contains(&self, p: DVec2) -> bool {
        p.x.abs() <= 0.5 * self.width && p.y >= 0.0 && p.y <= self.height
    }

    fn container(&self) -> Option<Container> {
        let w = 0.5 * self.width;
        Some(Container {
            top: self.height,
            top_width: self.width,
            centre_x: 0.0,
            exit: None,
            region: Aabb::new(DVec2::new(-w, 0.0), DVec2::new(w, self.height)),
        })
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("width", self.width)?;
        positive("height", self.height)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "WalledBox",
        summary: "floor and two side walls, open top; nothing exits",
        example: "type = \"WalledBox\"\nwidth = 83.0\nheight = 60.0",
    }
}
