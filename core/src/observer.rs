//! Measurements.

use std::fmt::Debug;

use crate::any::AsAny;
use crate::engine::{RunPlan, StepInfo};
use crate::error::{Error, FieldError, Result};
use crate::event::Event;
use crate::world::World;

/// Measures something during the measurement window.
///
/// Contract, in order: [`Observer::setup`] once, after the warm-up; then for
/// every measured step, [`Observer::on_event`] for each of the step's events
/// and [`Observer::observe`] with the world after the step; finally
/// [`Observer::finish`], which returns the typed result serialised to JSON;
/// later, [`Observer::merge`] may combine the results of a point's replicas.
/// Observers read the world; they never change it.
#[typetag::serde(tag = "type")]
pub trait Observer: AsAny + Debug + Send + Sync + dyn_clone::DynClone {
    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Called once per replica, before [`Observer::setup`], by runs that
    /// keep files (`discflow run`): the output folder and the replica's
    /// name (`p0000-r0000`). Observers that write files of their own put
    /// them under `dir`; the default ignores it.
    fn set_output(&mut self, _dir: &std::path::Path, _replica: &str) {}

    /// Called once, when the measurement window starts.
    fn setup(&mut self, _world: &World, _plan: &RunPlan) -> Result<()> {
        Ok(())
    }

    /// Called for each event of a measured step.
    fn on_event(&mut self, _event: &Event, _info: &StepInfo) {}

    /// Called after each measured step.
    fn observe(&mut self, _world: &World, _info: &StepInfo) {}

    /// The result, as JSON (a serialised result struct).
    fn finish(&mut self, world: &World, plan: &RunPlan) -> Result<serde_json::Value>;

    /// Combines the results of several replicas of one point (those that
    /// did not clog) into one, for the summary and the figures; `None` when
    /// this observer has nothing to combine.
    fn merge(&self, _results: &[serde_json::Value]) -> Option<serde_json::Value> {
        None
    }

    /// The partial result so far, for a checkpoint taken during the
    /// measurement window. The default says that this observer cannot be
    /// checkpointed (a scenario with `run.checkpoint` then fails up front).
    fn save_state(&self) -> Result<serde_json::Value> {
        Err(Error::Run {
            step: 0,
            message: format!(
                "observer {} cannot save checkpoints (it does not implement save_state)",
                self.typetag_name()
            ),
        })
    }

    /// Restores what [`Observer::save_state`] saved (after
    /// [`Observer::setup`]), so that the rest of the window continues it.
    fn restore_state(&mut self, _state: serde_json::Value) -> Result<()> {
        Err(Error::Run {
            step: 0,
            message: format!(
                "observer {} cannot restore checkpoints",
                self.typetag_name()
            ),
        })
    }
}

dyn_clone::clone_trait_object!(Observer);
