//! Monitors of the flow: what leaves, when the flow stops, and what is done
//! about it.
//!
//! Counting egress, detecting clogs and breaking them are not the engine's:
//! they are monitors, which any model family uses alike
//! (`discflow_observers::flow`: `EgressCount`, `ClogWatch`, `Unclog`, built
//! by the scenario loader from `[run]` and `[unclog]`). The engine only orders
//! them: after each measured step, once the observers have seen it, each
//! monitor in turn sees the step's events, and may change the world (break
//! a clog, with the dynamics' random stream) or end the measurement window.
//! Unlike an observer, a monitor may act; like one, it keeps a result, which
//! the replica's results hold under its name.

use std::fmt::Debug;

use crate::clock::Mark;
use crate::engine::{RunPlan, StepInfo};
use crate::error::Result;
use crate::event::Event;
use crate::rng::SimRng;
use crate::world::World;

/// What a monitor asks for after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Verdict {
    /// The monitor moved particles (a perturbation): the dynamics are told
    /// before anything else reads them ([`crate::Dynamics::world_changed`]).
    pub perturbed: bool,
    /// End the measurement window after this step (a clogged run that need
    /// not go on, the last perturbation allowed).
    pub end_window: bool,
}

impl Verdict {
    /// Go on.
    pub const CONTINUE: Verdict = Verdict {
        perturbed: false,
        end_window: false,
    };
    /// End the window after this step.
    pub const END_WINDOW: Verdict = Verdict {
        perturbed: false,
        end_window: true,
    };
    /// Go on, the world perturbed.
    pub const PERTURBED: Verdict = Verdict {
        perturbed: true,
        end_window: false,
    };
}

/// Follows the flow through the measurement window.
///
/// Contract: [`Monitor::setup`] when the window starts; after each measured
/// step — its observers done — [`Monitor::after_step`] with the step's
/// events and where the window is, in the order the monitors were given;
/// finally [`Monitor::finish`] with where the window ended. A monitor that
/// changes the world keeps its invariants (as a perturbation does), draws
/// randomness from `rng` only, and says so in its verdict
/// ([`Verdict::perturbed`]). [`Monitor::save_state`] and
/// [`Monitor::restore_state`] carry its tally through a checkpoint.
///
/// ```
/// use discflow_core::clock::Mark;
/// use discflow_core::monitor::{Monitor, Verdict};
/// use discflow_core::{Event, Result, RunPlan, SimRng, StepInfo, World, serde_json};
///
/// /// Ends the window once `n` particles have left.
/// #[derive(Debug, Clone)]
/// struct FirstN { n: u64, seen: u64 }
///
/// impl Monitor for FirstN {
///     fn name(&self) -> &'static str { "first_n" }
///     fn setup(&mut self, _plan: &RunPlan) { self.seen = 0; }
///     fn after_step(&mut self, events: &[Event], _info: &StepInfo, _w: &mut World, _r: &mut SimRng) -> Result<Verdict> {
///         self.seen += events.iter().filter(|e| matches!(e, Event::Egress { .. })).count() as u64;
///         Ok(if self.seen >= self.n { Verdict::END_WINDOW } else { Verdict::CONTINUE })
///     }
///     fn finish(&self, end: Mark) -> serde_json::Value {
///         serde_json::json!({ "seen": self.seen, "steps": end.step })
///     }
///     fn save_state(&self) -> Result<serde_json::Value> { Ok(self.seen.into()) }
///     fn restore_state(&mut self, v: serde_json::Value) -> Result<()> {
///         self.seen = discflow_core::checkpoint::load_state("monitor first_n", v)?;
///         Ok(())
///     }
/// }
/// # let _ = FirstN { n: 3, seen: 0 };
/// ```
pub trait Monitor: Debug + Send + Sync + dyn_clone::DynClone {
    /// Its key in the replica's results.
    fn name(&self) -> &'static str;

    /// Called when the measurement window starts, and before its state is
    /// restored from a checkpoint.
    fn setup(&mut self, _plan: &RunPlan) {}

    /// Called after each measured step, after the observers.
    fn after_step(
        &mut self,
        events: &[Event],
        info: &StepInfo,
        world: &mut World,
        rng: &mut SimRng,
    ) -> Result<Verdict>;

    /// Its result, where the window ended (`end`: the steps and model time
    /// measured).
    fn finish(&self, end: Mark) -> serde_json::Value;

    /// Its tally so far, for a checkpoint.
    fn save_state(&self) -> Result<serde_json::Value>;

    /// Restores what [`Monitor::save_state`] saved, after
    /// [`Monitor::setup`].
    fn restore_state(&mut self, state: serde_json::Value) -> Result<()>;
}

dyn_clone::clone_trait_object!(Monitor);
