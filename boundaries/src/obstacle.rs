//! Fixed obstacles of any number of discs and walls.

use discflow_core::error::positive;
use discflow_core::geometry::{Path, Xy, nearest_surface};
use discflow_core::{
    Boundary, Container, DVec2, FieldError, PluginInfo, PluginKind, Primitive, Surface, inventory,
};
use serde::{Deserialize, Serialize};

/// One fixed disc of an [`Obstacle`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixedDisc {
    /// Its centre `[x, y]`.
    pub centre: Xy,
    /// Its diameter.
    pub diameter: f64,
}

/// Fixed obstacles: solid discs and thin walls (paths of segments and
/// arcs), as many as needed — two obstacles side by side, a row of posts,
/// a plate. Each disc must sit inside the container and leave the
/// smallest disc room to pass beside its walls.
///
/// ```toml
/// [[boundaries]]
/// type = "Obstacle"
/// discs = [{ centre = [-6.0, 15.0], diameter = 5.0 }, { centre = [6.0, 15.0], diameter = 5.0 }]
/// walls = [[[-3.0, 25.0], [3.0, 25.0]]]   # optional: paths, each a list of points and arcs
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// The solid discs.
    #[serde(default)]
    pub discs: Vec<FixedDisc>,
    /// The thin walls.
    #[serde(default)]
    pub walls: Vec<Path>,
}

impl Obstacle {
    fn disc_pieces(&self) -> Vec<Primitive> {
        self.discs
            .iter()
            .map(|d| Primitive::disc(d.centre.0, d.diameter))
            .collect()
    }

    fn pieces(&self) -> Vec<Primitive> {
        let mut all = self.disc_pieces();
        for w in &self.walls {
            all.extend(w.primitives(false).unwrap_or_default());
        }
        all
    }
}

#[typetag::serde]
impl Boundary for Obstacle {
    fn surface(&self, p: DVec2) -> Surface {
        nearest_surface(&self.pieces(), p)
    }

    fn primitives(&self) -> Option<Vec<Primitive>> {
        Some(self.pieces())
    }

    fn contains(&self, p: DVec2) -> bool {
        nearest_surface(&self.disc_pieces(), p).distance >= 0.0
    }

    fn validate(&self) -> Result<(), FieldError> {
        if self.discs.is_empty() && self.walls.is_empty() {
            return Err(FieldError::new(
                "discs",
                "expected at least one disc { centre = [x, y], diameter = d } or one wall",
            ));
        }
        for (i, d) in self.discs.iter().enumerate() {
            positive(&format!("discs.{i}.diameter"), d.diameter)?;
        }
        for (i, w) in self.walls.iter().enumerate() {
            w.primitives(false)
                .map_err(|e| e.within(format!("walls.{i}")))?;
        }
        Ok(())
    }

    fn check_fit(
        &self,
        container: Option<(&Container, &dyn Boundary)>,
        smallest: f64,
    ) -> Result<(), FieldError> {
        for (i, d) in self.disc_pieces().iter().enumerate() {
            crate::check_obstacle_fit(&[*d], "obstacle disc", container, smallest)
                .map_err(|e| e.within(format!("discs.{i}")))?;
        }
        for (i, w) in self.walls.iter().enumerate() {
            crate::check_path_inside(w, &format!("walls.{i}"), container)?;
        }
        Ok(())
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Boundary,
        name: "Obstacle",
        summary: "fixed obstacles: any number of solid discs and thin walls (two obstacles side by side, posts, plates)",
        example: "type = \"Obstacle\"\ndiscs = [{ centre = [-6.0, 15.0], diameter = 5.0 }, { centre = [6.0, 15.0], diameter = 5.0 }]\nwalls = [[[-3.0, 25.0], [3.0, 25.0]]]   # optional",
    }
}
