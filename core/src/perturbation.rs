//! Perturbations that break a clog so that the flow goes on (`[unclog]`).

use std::fmt::Debug;

use crate::dynamics::ModelInfo;
use crate::error::{FieldError, Result};
use crate::recycler::Recycler;
use crate::rng::SimRng;
use crate::world::World;

/// Acts on a world in which no particle has left for `[unclog] after` model
/// time, to break the arch that holds the flow: the engine calls
/// [`Perturbation::perturb`] between two measured steps, then goes on; the
/// perturbation takes no model time. It draws only from `rng` (the
/// replica's dynamics stream, so runs stay reproducible), and keeps the
/// world's invariants: no new overlaps for hard discs, no disc moved
/// through the exit (`recycler.has_left`) or out of the container.
///
/// ```
/// use discflow_core::{Perturbation, Recycler, Result, SimRng, World};
/// use serde::{Deserialize, Serialize};
///
/// /// Stops every disc (an MD clog then restarts from rest).
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// struct Halt {}
///
/// #[typetag::serde]
/// impl Perturbation for Halt {
///     fn perturb(&mut self, world: &mut World, _: &mut SimRng, _: &Recycler) -> Result<()> {
///         for v in &mut world.particles_mut().velocity {
///             *v = discflow_core::DVec2::ZERO;
///         }
///         Ok(())
///     }
/// }
/// ```
#[typetag::serde(tag = "type")]
pub trait Perturbation: Debug + Send + Sync + dyn_clone::DynClone {
    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }
    /// Checks that this perturbation can act on the states of `model`
    /// (hard discs without velocities, or soft discs with them:
    /// [`ModelInfo::inertial`]); the error names the field. Default: any.
    fn validate_for(&self, _model: &ModelInfo) -> Result<(), FieldError> {
        Ok(())
    }
    /// Perturbs the clogged world.
    fn perturb(&mut self, world: &mut World, rng: &mut SimRng, recycler: &Recycler) -> Result<()>;
}

dyn_clone::clone_trait_object!(Perturbation);
