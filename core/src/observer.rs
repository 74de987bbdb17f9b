//! Measurements.

use std::fmt::Debug;

use crate::engine::{RunPlan, StepInfo};
use crate::error::{Error, FieldError, Result};
use crate::event::Event;
use crate::outputs::{FigureSpec, Highlight, MapFigure, TableSpec};
use crate::trigger::Trigger;
use crate::world::World;

/// Measures something during the measurement window.
///
/// Contract, in order: [`Observer::setup`] once, after the warm-up; then for
/// every measured step, [`Observer::on_event`] for each of the step's events
/// and, when its trigger fires (`every` in the scenario, else
/// [`Observer::default_trigger`]), [`Observer::observe`] with the world
/// after the step; finally [`Observer::finish`], which returns the typed
/// result serialised to JSON. Later, [`Observer::merge`] combines the
/// results of a point's replicas; the figures and tables it declares
/// ([`Observer::figures`], [`Observer::tables`]) are drawn from that
/// combination. Observers read the world; they never change it.
///
/// ```
/// use discflow_core::{Event, Observer, Result, RunPlan, StepInfo, World, serde_json};
/// use discflow_core::outputs::{Axis, FigureSpec, Plot};
/// use serde::{Deserialize, Serialize};
///
/// /// How many particles came back, and the mean height they came back at.
/// #[derive(Debug, Clone, Default, Serialize, Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct Reentries {
///     #[serde(skip)]
///     heights: Vec<f64>,
/// }
///
/// #[typetag::serde]
/// impl Observer for Reentries {
///     fn on_event(&mut self, event: &Event, _info: &StepInfo) {
///         if let Event::Reentry { position, .. } = event {
///             self.heights.push(position.y);
///         }
///     }
///     fn finish(&mut self, _world: &World, _plan: &RunPlan) -> Result<serde_json::Value> {
///         let n = self.heights.len() as f64;
///         let mean = self.heights.iter().sum::<f64>() / n.max(1.0);
///         Ok(serde_json::json!({ "count": self.heights.len(), "mean_height": mean }))
///     }
///     fn figures(&self) -> Vec<FigureSpec> {
///         vec![FigureSpec {
///             stem: "reentry-height".into(),
///             title: "mean reentry height".into(),
///             x: Axis::linear(""),
///             y: Axis::linear("y"),
///             plot: Plot::Points { y: "/mean_height".into(), error: None },
///         }]
///     }
/// }
///
/// let o: Box<dyn Observer> = discflow_core::toml::from_str("type = \"Reentries\"").unwrap();
/// assert_eq!(o.figures()[0].stem, "reentry-height");
/// ```
#[typetag::serde(tag = "type")]
pub trait Observer: Debug + Send + Sync + dyn_clone::DynClone {
    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Checks that this observer can watch `model` (its family, the columns
    /// it keeps: [`crate::Model::columns`]); called when the scenario is
    /// loaded, so a mismatch stops the run before it starts. The error names
    /// the field and says why. Default: any model.
    fn validate_for(&self, _model: &dyn crate::Model) -> Result<(), FieldError> {
        Ok(())
    }

    /// Whether this observer's combination needs every replica of a point,
    /// the clogged ones too (a study of clogs): the run must then not mark
    /// replicas clogged (`run.clog_time = inf`), which the loader checks.
    /// Default: no.
    fn combines_every_replica(&self) -> bool {
        false
    }

    /// When [`Observer::observe`] is called if the scenario does not say
    /// (`every`): after every step.
    fn default_trigger(&self) -> Trigger {
        Trigger::EVERY_STEP
    }

    /// Whether this observer must see every step (its measure is wrong
    /// otherwise, as a clog detector's): the loader then refuses an
    /// `every`. Default: no.
    fn watches_every_step(&self) -> bool {
        false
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

    /// Called after a measured step when the observer's trigger fires.
    fn observe(&mut self, _world: &World, _info: &StepInfo) {}

    /// The result, as JSON (a serialised result struct).
    fn finish(&mut self, world: &World, plan: &RunPlan) -> Result<serde_json::Value>;

    /// Combines the results of several replicas of one point (those that
    /// did not clog) into one, for the summary, the figures and the tables;
    /// `None` when this observer has nothing to combine.
    fn merge(&self, _results: &[serde_json::Value]) -> Option<serde_json::Value> {
        None
    }

    /// The figures drawn from the combined results (default: none).
    fn figures(&self) -> Vec<FigureSpec> {
        Vec::new()
    }

    /// The tables written from the combined results (default: none).
    fn tables(&self) -> Vec<TableSpec> {
        Vec::new()
    }

    /// The heat maps drawn from each point's combined result, and written
    /// as `.npy` (default: none).
    fn maps(&self) -> Vec<MapFigure> {
        Vec::new()
    }

    /// What to point out in a picture of `world` (`discflow snapshot`
    /// draws it over the discs); called on the configured observer, with
    /// no [`Observer::setup`] before it. Default: nothing.
    fn highlights(&self, _world: &World) -> Vec<Highlight> {
        Vec::new()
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

/// The replica results [`Observer::merge`] receives, read as the
/// observer's result type `T`; a result that is not a `T` is left out.
pub fn results_of<T: serde::de::DeserializeOwned>(results: &[serde_json::Value]) -> Vec<T> {
    results
        .iter()
        .filter_map(|v| T::deserialize(v).ok())
        .collect()
}

/// The keys of a scenario's observers in result files, from their type
/// names in scenario order: the type name, and `Name_2`, `Name_3`, ... for
/// further observers of the same type. The replica files and the summary
/// both use it, so every observer's results are found and combined.
///
/// ```
/// let keys = discflow_core::observer::keys(["FlowRate", "HitStatistics", "FlowRate"]);
/// assert_eq!(keys, ["FlowRate", "HitStatistics", "FlowRate_2"]);
/// ```
pub fn keys<'a>(type_names: impl IntoIterator<Item = &'a str>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for name in type_names {
        let mut key = name.to_string();
        let mut k = 2;
        while out.contains(&key) {
            key = format!("{name}_{k}");
            k += 1;
        }
        out.push(key);
    }
    out
}

/// An observer and when it observes.
#[derive(Debug, Clone)]
pub struct Scheduled {
    /// The observer.
    pub observer: Box<dyn Observer>,
    /// When its [`Observer::observe`] is called.
    pub trigger: Trigger,
}
