//! # discflow-boundaries
//!
//! Fixed geometry and what happens at its edges (SPEC §1):
//!
//! - [`Vessel`]: a container of any outline, its side walls paths of
//!   segments and arcs (silos, asymmetric hoppers, funnels with a neck);
//! - [`Hopper`]: the paper's symmetric hopper, a shorthand for a vessel,
//!   optionally cut at a height (`J_i`);
//! - [`Wall`]: a thin wall along a path of segments and arcs;
//! - [`Obstacle`]: fixed obstacles of any number of discs and walls;
//! - [`DiscObstacle`]: one fixed disc (the paper's round obstacle);
//! - [`FlatObstacle`]: three fixed discs side by side;
//! - [`Lid`]: a damped horizontal wall (MD `J_i` runs);
//! - [`PeriodicBox`], [`WalledBox`]: the benchmark containers;
//! - [`BelowLine`]: an exit line;
//! - [`TopWindow`]: reinjection at the top border (Monte Carlo);
//! - [`ShiftUp`]: reinjection by a vertical shift (molecular dynamics).

pub mod below_line;
pub mod disc_obstacle;
pub mod flat_obstacle;
pub mod hopper;
pub mod lid;
pub mod obstacle;
pub mod periodic_box;
pub mod shift_up;
pub mod top_window;
pub mod vessel;
pub mod wall;
pub mod walled_box;

pub use lid::Lid;
pub use periodic_box::PeriodicBox;
pub use shift_up::ShiftUp;
pub use walled_box::WalledBox;

pub use below_line::BelowLine;
pub use disc_obstacle::DiscObstacle;
pub use flat_obstacle::FlatObstacle;
pub use hopper::Hopper;
pub use obstacle::{FixedDisc, Obstacle};
pub use top_window::TopWindow;
pub use vessel::Vessel;
pub use wall::Wall;

use discflow_core::{Boundary, Container, DVec2, FieldError, Primitive};

/// Checks that fixed discs (an obstacle) sit inside the container, do not
/// cross its walls, and leave room for the smallest disc to pass.
pub(crate) fn check_obstacle_fit(
    discs: &[Primitive],
    what: &str,
    container: Option<(&Container, &dyn Boundary)>,
    smallest: f64,
) -> Result<(), FieldError> {
    let Some((_, walls)) = container else {
        return Ok(());
    };
    let mut gap = f64::INFINITY;
    for d in discs {
        let Primitive::Disc { centre, radius } = *d else {
            continue;
        };
        if !walls.contains(centre) {
            return Err(FieldError::new(
                "",
                format!(
                    "the {what} centred at ({}, {}) is outside the container",
                    centre.x, centre.y
                ),
            ));
        }
        gap = gap.min(walls.surface(centre).distance - radius);
    }
    if gap < 0.0 {
        return Err(FieldError::new(
            "",
            format!(
                "the {what} crosses the container walls (by {:.3} d); move it up or make it smaller",
                -gap
            ),
        ));
    }
    if gap < smallest {
        return Err(FieldError::new(
            "",
            format!(
                "the {what} leaves a gap of {gap:.3} d beside the walls, narrower than the \
                 smallest disc ({smallest} d): nothing could pass"
            ),
        ));
    }
    Ok(())
}

/// The nearest of several primitives, as a surface.
pub(crate) fn nearest(prims: &[Primitive], p: DVec2) -> discflow_core::Surface {
    discflow_core::geometry::nearest_surface(prims, p)
}

/// Checks that every point of a wall's path lies inside the container;
/// `field` names the path.
pub(crate) fn check_path_inside(
    path: &discflow_core::geometry::Path,
    field: &str,
    container: Option<(&Container, &dyn Boundary)>,
) -> Result<(), FieldError> {
    let Some((_, walls)) = container else {
        return Ok(());
    };
    match path.points(0.5).into_iter().find(|p| !walls.contains(*p)) {
        None => Ok(()),
        Some(p) => Err(FieldError::new(
            field,
            format!(
                "the wall passes through ({:.3}, {:.3}), outside the container",
                p.x, p.y
            ),
        )),
    }
}
