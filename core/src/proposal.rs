//! Trial moves.

use std::fmt::Debug;

use glam::DVec2;

use crate::error::{FieldError, Result};
use crate::rng::SimRng;
use crate::world::World;

/// Proposes a trial displacement for one particle (Monte Carlo).
///
/// Contract: [`MoveProposal::propose`] is called once per particle per
/// cycle, in the cycle's random order, with the world as it is at that
/// moment; it returns the displacement to try (the acceptance rule then
/// decides). It must draw its randomness from `rng` only, so runs are
/// reproducible. It is called about 10^7 times a second: keep it lean.
///
/// ```
/// use discflow_core::{DVec2, MoveProposal, SimRng, World, rng};
/// use serde::{Deserialize, Serialize};
///
/// /// Steps uniform in a square of half-side `delta`.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct Square { delta: f64 }
///
/// #[typetag::serde]
/// impl MoveProposal for Square {
///     fn propose(&mut self, _i: usize, _world: &World, rng: &mut SimRng) -> DVec2 {
///         DVec2::new(rng::uniform_in(rng, -self.delta, self.delta),
///                    rng::uniform_in(rng, -self.delta, self.delta))
///     }
/// }
/// ```
#[typetag::serde(tag = "type")]
pub trait MoveProposal: Debug + Send + Sync + dyn_clone::DynClone {
    /// The displacement to try for particle `i`.
    fn propose(&mut self, i: usize, world: &World, rng: &mut SimRng) -> DVec2;

    /// Checks the fields; the error names the field (`"sigma"`).
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Called once per replica before the first step.
    fn setup(&mut self, _world: &World) -> Result<()> {
        Ok(())
    }
}

dyn_clone::clone_trait_object!(MoveProposal);
