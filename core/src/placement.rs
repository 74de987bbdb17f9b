//! Initial states.

use std::fmt::Debug;

use crate::error::FieldError;
use crate::rng::SimRng;
use crate::world::World;

/// Builds the initial state of a replica.
///
/// Contract: the world arrives with every particle waiting (outside the
/// grid) and diameters, masses and groups set; `place` activates every
/// particle with [`World::activate`] (and may set velocities), drawing
/// randomness only from `rng`. When the particles do not fit it returns an
/// error that says how many did.
#[typetag::serde(tag = "type")]
pub trait Placement: Debug + Send + Sync + dyn_clone::DynClone {
    /// Places every particle.
    fn place(&self, world: &mut World, rng: &mut SimRng) -> Result<(), FieldError>;

    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }
}

dyn_clone::clone_trait_object!(Placement);
