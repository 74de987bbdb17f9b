//! Acceptance of trial moves.

use std::fmt::Debug;

use crate::error::{FieldError, Result};
use crate::rng::SimRng;
use crate::trial::Trial;
use crate::world::World;

/// Accepts or rejects a trial move (Monte Carlo).
///
/// Contract: [`AcceptanceRule::accept`] is called right after
/// [`crate::MoveProposal::propose`], with the particle still at
/// [`Trial::from`]; it returns whether the particle moves to [`Trial::to`].
/// It reads the world (for example [`World::trial_overlaps`]) and draws
/// any randomness from `rng`; it never changes the world — the dynamics
/// applies an accepted move. It is called once per trial, about 10^7 times
/// a second: keep it lean.
///
/// A rule written in another crate runs at the speed of the built-in ones
/// once its (proposal, rule) pair is registered with
/// `discflow_models::monte_carlo_kernel!`.
///
/// ```
/// use discflow_core::{AcceptanceRule, SimRng, Trial, World, rng};
/// use serde::{Deserialize, Serialize};
///
/// /// Hard discs, but a move that goes up is accepted only with probability `p_up`.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct Reluctant { p_up: f64 }
///
/// #[typetag::serde]
/// impl AcceptanceRule for Reluctant {
///     fn accept(&mut self, trial: &Trial, world: &World, rng: &mut SimRng) -> bool {
///         (trial.displacement().y <= 0.0 || rng::uniform(rng) < self.p_up)
///             && !world.trial_overlaps(trial)
///     }
/// }
///
/// let rule: Box<dyn AcceptanceRule> = toml::from_str("type = \"Reluctant\"\np_up = 0.5").unwrap();
/// assert!(rule.hard_core());
/// ```
#[typetag::serde(tag = "type")]
pub trait AcceptanceRule: Debug + Send + Sync + dyn_clone::DynClone {
    /// Whether the trial's particle moves.
    fn accept(&mut self, trial: &Trial, world: &World, rng: &mut SimRng) -> bool;

    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Called once per replica before the first step. Any state the rule
    /// keeps must be derived here: checkpoints do not save it.
    fn setup(&mut self, _world: &World) -> Result<()> {
        Ok(())
    }

    /// Whether accepted positions never overlap anything (`--check` then
    /// scans for overlaps). Default: yes.
    fn hard_core(&self) -> bool {
        true
    }
}

dyn_clone::clone_trait_object!(AcceptanceRule);
