//! A wall of any shape.

use discflow_core::error::positive;
use discflow_core::geometry::{Path, nearest_surface};
use discflow_core::{
    Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface, inventory,
};
use serde::{Deserialize, Serialize};

/// A thin fixed wall along a path of straight segments and circular arcs,
/// open or `closed` (the last point joined back to the first): a baffle, a
/// curved deflector, an inner lining. Discs may be on either side of it;
/// it is no container. Its contacts are damped `damping` times as much as
/// other walls (molecular dynamics).
///
/// ```toml
/// [[boundaries]]
/// type = "Wall"
/// path = [[-8.0, 25.0], { centre = [0.0, 25.0], angle = -3.14159 }]   # a half-ring arching over x = 0
/// closed = false   # optional
/// damping = 1.0    # optional
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    /// The wall: points `[x, y]` joined by segments, and arcs
    /// `{ centre = [x, y], angle = a }`.
    pub path: Path,
    /// Whether the last point joins the first.
    #[serde(default)]
    pub closed: bool,
    /// Factor on the contact law's damping (molecular dynamics).
    #[serde(default = "one")]
    pub damping: f64,
}

fn one() -> f64 {
    1.0
}

impl Wall {
    fn pieces(&self) -> Vec<Primitive> {
        self.path.primitives(self.closed).unwrap_or_default()
    }
}

#[typetag::serde]
impl Boundary for Wall {
    fn surface(&self, p: DVec2) -> Surface {
        nearest_surface(&self.pieces(), p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(self.pieces())
    }

    fn damping(&self) -> f64 {
        self.damping
    }

    fn validate(&self) -> Result<(), FieldError> {
        self.path
            .primitives(self.closed)
            .map_err(|e| e.within("path"))?;
        positive("damping", self.damping)
    }

    fn check_fit(
        &self,
        container: Option<(&Container, &dyn Boundary)>,
        _smallest: f64,
    ) -> Result<(), FieldError> {
        crate::check_path_inside(&self.path, "path", container)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "Wall",
        summary: "a thin wall along a path of segments and arcs, open or closed (baffles, deflectors, custom linings)",
        example: "type = \"Wall\"\npath = [[-8.0, 25.0], { centre = [0.0, 25.0], angle = -3.14159 }]\nclosed = false   # optional\ndamping = 1.0    # optional (MD)",
    }
}
