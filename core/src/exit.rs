//! Where particles leave the system.

use std::fmt::Debug;

use glam::DVec2;

use crate::error::FieldError;

/// Says when a particle has left (gone through the orifice, below the cut).
///
/// Without an `[exit]` table a scenario uses its container's exit line
/// (`y < 0` for a hopper, `y < H` for a cut hopper).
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
