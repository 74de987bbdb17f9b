//! Breaking clogs on purpose (`[unclog]`).

use discflow_core::clock::{Mark, Span};
use discflow_core::monitor::{Monitor, Verdict};
use discflow_core::{
    Event, Perturbation, Recycler, Result, RunPlan, SimRng, StepInfo, World, checkpoint,
};
use serde::{Deserialize, Serialize};

/// `[unclog]`: once no particle has left for more than `after` (or since
/// its last perturbation), runs the perturbation — with the dynamics'
/// random stream, respecting the scenario's exit — and goes on; after `max`
/// perturbations it ends the window. Its name in results: `Unclog`.
#[derive(Debug, Clone)]
pub struct Unclog {
    after: Span,
    max: Option<u64>,
    perturbation: Box<dyn Perturbation>,
    recycler: Recycler,
    run: State,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct State {
    unclogs: u64,
    last_egress: Mark,
    last_unclog: Mark,
}

/// What [`Unclog`] did.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UnclogTally {
    /// Perturbations run.
    pub unclogs: u64,
}

impl Unclog {
    /// Its name in results.
    pub const NAME: &'static str = "Unclog";

    /// Runs `perturbation` after `after` without egress, at most `max`
    /// times; `recycler` is the scenario's exit, which the perturbation
    /// must respect.
    pub fn new(
        after: Span,
        max: Option<u64>,
        perturbation: Box<dyn Perturbation>,
        recycler: Recycler,
    ) -> Self {
        Self {
            after,
            max,
            perturbation,
            recycler,
            run: State::default(),
        }
    }
}

impl Monitor for Unclog {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn setup(&mut self, _plan: &RunPlan) {
        self.run = State::default();
    }

    fn after_step(
        &mut self,
        events: &[Event],
        info: &StepInfo,
        world: &mut World,
        rng: &mut SimRng,
    ) -> Result<Verdict> {
        let st = &mut self.run;
        if super::egress_in(events) > 0 {
            st.last_egress = info.mark();
        }
        // the later of the last egress and the last perturbation
        let since = if st.last_unclog.step > st.last_egress.step {
            st.last_unclog
        } else {
            st.last_egress
        };
        let (steps, time) = info.mark().since(since);
        if !self.after.exceeded(steps, time) {
            return Ok(Verdict::CONTINUE);
        }
        self.perturbation.perturb(world, rng, &self.recycler)?;
        st.unclogs += 1;
        st.last_unclog = info.mark();
        Ok(Verdict {
            perturbed: true,
            end_window: self.max.is_some_and(|m| st.unclogs >= m),
        })
    }

    fn finish(&self, _end: Mark) -> serde_json::Value {
        serde_json::json!(UnclogTally {
            unclogs: self.run.unclogs
        })
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        checkpoint::save_state(&self.run)
    }

    fn restore_state(&mut self, state: serde_json::Value) -> Result<()> {
        self.run = checkpoint::load_state("monitor Unclog", state)?;
        Ok(())
    }
}
