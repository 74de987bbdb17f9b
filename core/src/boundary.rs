//! Fixed geometry: hopper walls, obstacles, lids, boxes.

use std::fmt::Debug;

use glam::DVec2;

use crate::error::FieldError;
use crate::geometry::{Aabb, Primitive, Surface};

/// What a container boundary (a hopper, a box) tells the rest of the
/// system: where its top border is and where particles leave.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Container {
    /// Height of the top border (`L` for the paper hopper).
    pub top: f64,
    /// Width of the top border, centred on `x = centre_x`.
    pub top_width: f64,
    /// Horizontal centre of the container.
    pub centre_x: f64,
    /// Where disc centres may be placed initially (a box around the
    /// interior; placements also ask [`Boundary::contains`]). Its top is the
    /// top border: a placement keeps centres a radius below it.
    pub region: Aabb,
    /// Height of the exit line: particles whose centre goes below it have
    /// left (`0` for a hopper, `H` for a cut hopper); `None` for a closed box.
    pub exit: Option<f64>,
}

/// A fixed object that discs must not overlap.
///
/// Contract: a disc of radius `r` at `p` overlaps the boundary when
/// `surface(p).distance < r` (SPEC §1); the same surface gives the contact
/// force in molecular dynamics, pushing along `surface(p).normal`. The
/// boundary is compiled into the scene once per scenario and never changes
/// during a run; it is queried from any thread, so it keeps no state.
///
/// Implement [`Boundary::surface`]; implement [`Boundary::primitives`] too
/// when the surface is made of segments, arcs and discs, which puts the
/// boundary on the engine's inlined fast path and draws it (consecutive
/// primitives sharing an end point form a path: molecular dynamics counts
/// a contact at their joint once). A boundary without primitives returns an
/// [`Boundary::outline`] to be drawn. A container also says where its top
/// and its exit are ([`Boundary::container`]). Everything else has a
/// default.
///
/// ```
/// use discflow_core::{Boundary, DVec2, Primitive, Surface, geometry::nearest_surface};
/// use serde::{Deserialize, Serialize};
///
/// /// A horizontal floor at height `y`, from x = -10 to 10.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct Floor { y: f64 }
///
/// #[typetag::serde]
/// impl Boundary for Floor {
///     fn surface(&self, p: DVec2) -> Surface {
///         nearest_surface(&self.primitives().unwrap(), p)
///     }
///     fn primitives(&self) -> Option<Vec<Primitive>> {
///         Some(vec![Primitive::segment(DVec2::new(-10.0, self.y), DVec2::new(10.0, self.y))])
///     }
/// }
/// ```
#[typetag::serde(tag = "type")]
pub trait Boundary: Debug + Send + Sync + dyn_clone::DynClone {
    /// Signed distance from `p` to the surface (negative inside a solid) and
    /// the unit normal pointing from the surface toward `p`.
    fn surface(&self, p: DVec2) -> Surface;

    /// The surface as built-in primitives, when it can be described so.
    /// Contract: the nearest primitive agrees with [`Boundary::surface`].
    fn primitives(&self) -> Option<Vec<Primitive>> {
        None
    }

    /// The surface as primitives to draw (figures, snapshots). Default: the
    /// [`Boundary::primitives`], or nothing; a boundary without primitives
    /// returns an approximation (a polyline of segments), or it is not
    /// drawn.
    fn outline(&self) -> Vec<Primitive> {
        self.primitives().unwrap_or_default()
    }

    /// A box holding the whole surface; `None` when unbounded.
    fn bounds(&self) -> Option<Aabb> {
        self.primitives()
            .and_then(|p| p.iter().map(Primitive::bounds).reduce(Aabb::union))
    }

    /// Whether `p` is on the side particles may occupy (inside a hopper,
    /// outside an obstacle). Used by placements and invariant checks.
    fn contains(&self, _p: DVec2) -> bool {
        true
    }

    /// Factor on the contact law's damping for discs touching this boundary
    /// (molecular dynamics): 1 for walls; the paper's lid uses 50.
    fn damping(&self) -> f64 {
        1.0
    }

    /// `Some(box)` when this boundary makes space periodic: positions wrap
    /// around the box and distances take the minimum image. At most one.
    fn periodic(&self) -> Option<Aabb> {
        None
    }

    /// `Some` when this boundary is the system's container.
    fn container(&self) -> Option<Container> {
        None
    }

    /// Checks this boundary's own fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Checks that this boundary fits with the container (an obstacle inside
    /// the hopper, not crossing its walls). `smallest` is the smallest disc
    /// diameter. Called after every boundary validated itself.
    fn check_fit(
        &self,
        _container: Option<(&Container, &dyn Boundary)>,
        _smallest: f64,
    ) -> Result<(), FieldError> {
        Ok(())
    }
}

dyn_clone::clone_trait_object!(Boundary);
