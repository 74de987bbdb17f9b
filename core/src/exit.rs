//! Where particles leave the system.

use std::fmt::Debug;

use glam::DVec2;

use crate::error::FieldError;

/// Says when a particle has left (gone through the orifice, below the cut).
///
/// Contract: [`Exit::has_left`] is asked after every accepted Monte Carlo
/// move and, in molecular dynamics, for every particle after every drift;
/// a particle that has left is handed to the reinjection
/// ([`crate::Recycler`]). It must depend on the position only. Without an
/// `[exit]` table a scenario uses its container's exit line (`y < 0` for a
/// hopper, `y < H` for a cut hopper); an exit that is such a line says so
/// with [`Exit::below`] and is then tested inline.
///
/// ```
/// use discflow_core::{DVec2, Exit, ExitRule};
/// use serde::{Deserialize, Serialize};
///
/// /// Out once through the floor or past either side wall.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// struct Outside { half_width: f64 }
///
/// #[typetag::serde]
/// impl Exit for Outside {
///     fn has_left(&self, p: DVec2) -> bool {
///         p.y < 0.0 || p.x.abs() > self.half_width
///     }
/// }
///
/// let rule = ExitRule::from_plugin(Box::new(Outside { half_width: 5.0 }));
/// assert!(rule.has_left(DVec2::new(6.0, 3.0)) && !rule.has_left(DVec2::new(0.0, 3.0)));
/// ```
#[typetag::serde(tag = "type")]
pub trait Exit: Debug + Send + Sync + dyn_clone::DynClone {
    /// Whether a particle whose centre is at `p` has left.
    fn has_left(&self, p: DVec2) -> bool;

    /// `Some(h)` when this exit is exactly "the centre is below `y = h`";
    /// the engine then tests it inline.
    fn below(&self) -> Option<f64> {
        None
    }

    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }
}

dyn_clone::clone_trait_object!(Exit);

/// An exit compiled for the hot loop.
#[derive(Debug, Clone)]
pub enum ExitRule {
    /// Nothing ever leaves (a closed box).
    Never,
    /// The centre is below `y = h`.
    Below(f64),
    /// A user's exit, asked through its trait object.
    Custom(Box<dyn Exit>),
}

impl ExitRule {
    /// Compiles an exit plugin.
    pub fn from_plugin(exit: Box<dyn Exit>) -> Self {
        match exit.below() {
            Some(h) => ExitRule::Below(h),
            None => ExitRule::Custom(exit),
        }
    }

    /// Whether a particle at `p` has left.
    #[inline(always)]
    pub fn has_left(&self, p: DVec2) -> bool {
        match self {
            ExitRule::Never => false,
            ExitRule::Below(h) => p.y < *h,
            ExitRule::Custom(e) => e.has_left(p),
        }
    }
}
