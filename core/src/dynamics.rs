//! Models: how the world advances.

use std::fmt::Debug;

use crate::any::AsAny;
use crate::error::{Error, FieldError, Result};
use crate::event::Events;
use crate::exit::ExitRule;
use crate::reinjection::Reinjection;
use crate::rng::SimRng;
use crate::world::World;

/// A model as written in a scenario file (`[model] type = "MonteCarlo"`):
/// configuration that builds the per-replica [`Dynamics`].
#[typetag::serde(tag = "type")]
pub trait Model: AsAny + Debug + Send + Sync + dyn_clone::DynClone {
    /// Checks the fields; the error names the field (`"proposal.sigma"`).
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Number of steps in `duration` of model time (`run.warmup`,
    /// `run.measure`): cycles for Monte Carlo, `duration / dt` for MD.
    /// The error says what was expected (the caller adds the field).
    fn steps(&self, duration: f64) -> Result<u64, String>;

    /// Model time of one step: 1 cycle, or `dt`.
    fn step_time(&self) -> f64;

    /// What one unit of model time is called, for flow rates ("cycle").
    fn time_unit(&self) -> &'static str;

    /// Whether discs never overlap each other or a boundary (hard-core
    /// Monte Carlo); `discflow run --check` then scans for overlaps.
    fn hard_core(&self) -> bool {
        true
    }

    /// Type name of the placement used when the scenario names none.
    fn default_placement(&self) -> &'static str {
        "RandomSequential"
    }

    /// Type name of the reinjection used when the scenario names none.
    fn default_reinjection(&self) -> &'static str {
        "TopWindow"
    }

    /// Side of the neighbour-grid cells for discs up to `max_diameter`.
    fn cell_size(&self, max_diameter: f64) -> f64 {
        max_diameter
    }

    /// Builds the dynamics of one replica. `reinjection` is `None` when the
    /// scenario has no exit.
    fn build(
        &self,
        world: &World,
        exit: ExitRule,
        reinjection: Option<Box<dyn Reinjection>>,
    ) -> Result<Box<dyn Dynamics>>;
}

dyn_clone::clone_trait_object!(Model);

/// One replica's running model.
///
/// Contract: [`Dynamics::step`] advances the world by one step (one
/// position-update cycle, one time step), keeps the world's invariants (see
/// [`World`]) and pushes every egress, reentry and waiting particle into
/// `events`, which the engine has cleared.
pub trait Dynamics: Send {
    /// Called once before the first step.
    fn setup(&mut self, _world: &mut World, _rng: &mut SimRng) -> Result<()> {
        Ok(())
    }

    /// Advances one step.
    fn step(&mut self, world: &mut World, rng: &mut SimRng, events: &mut Events) -> Result<()>;

    /// Heap memory held by the dynamics (for `discflow bench`).
    fn heap_bytes(&self) -> usize {
        0
    }

    /// The per-replica state a checkpoint needs to continue this replica
    /// exactly (step counters, queues, permutations, force caches...):
    /// everything not in the world and not rebuilt by [`Dynamics::setup`].
    /// The default says that this model cannot be checkpointed.
    fn save_state(&self) -> Result<serde_json::Value> {
        Err(Error::Run {
            step: 0,
            message:
                "this model cannot save checkpoints (its dynamics do not implement save_state)"
                    .to_string(),
        })
    }

    /// Restores what [`Dynamics::save_state`] saved, after [`Dynamics::setup`]
    /// on the restored world.
    fn restore_state(&mut self, _world: &World, _state: serde_json::Value) -> Result<()> {
        Err(Error::Run {
            step: 0,
            message: "this model cannot restore checkpoints".to_string(),
        })
    }
}
