//! A periodic box: no walls, space wraps around.

use discflow_core::error::positive;
use discflow_core::{
    Aabb, Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface,
    inventory,
};
use serde::{Deserialize, Serialize};

/// The box `[-width/2, width/2] × [0, height]` with periodic edges: a disc
/// leaving one side comes back through the opposite one, and distances are
/// measured by the minimum image. Nothing exits. Used for the hard-disc
/// benchmarks.
///
/// ```toml
/// [[boundaries]]
/// type = "PeriodicBox"
/// width = 47.94
/// height = 47.94
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PeriodicBox {
    /// Width.
    pub width: f64,
    /// Height.
    pub height: f64,
}

impl PeriodicBox {
    fn area(&self) -> Aabb {
        Aabb::new(
            DVec2::new(-0.5 * self.width, 0.0),
            DVec2::new(0.5 * self.width, self.height),
        )
    }
}

#[typetag::serde]
impl Boundary for PeriodicBox {
    fn surface(&self, _p: DVec2) -> Surface {
        Surface::FAR
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(Vec::new())
    }

    fn bounds(&self) -> Option<Aabb> {
        Some(self.area())
    }

    fn periodic(&self) -> Option<Aabb> {
        Some(self.area())
    }

    fn contains(&self, p: DVec2) -> bool {
        self.area().contains(p)
    }

    fn container(&self) -> Option<Container> {
        Some(Container {
            top: self.height,
            top_width: self.width,
            centre_x: 0.0,
            exit: None,
            region: self.area(),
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
        name: "PeriodicBox",
        summary: "periodic box [-width/2, width/2] x [0, height]: space wraps around, nothing exits",
        example: "type = \"PeriodicBox\"\nwidth = 47.94\nheight = 47.94",
    }
}
