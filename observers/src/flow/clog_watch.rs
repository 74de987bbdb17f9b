//! Clog detection: the longest stretch without egress.

use discflow_core::clock::{Mark, Span};
use discflow_core::monitor::{Monitor, Verdict};
use discflow_core::{Clock, Event, Result, RunPlan, SimRng, StepInfo, World, checkpoint};
use serde::{Deserialize, Serialize};

/// Watches for clogs: the longest stretch of the measurement window without
/// egress, counting stretches that touch its start or its end, and whether
/// it is longer than `threshold` (`run.clog_time`: the replica is then
/// clogged and left out of a point's averages). With `stop`
/// (`run.stop_when_clogged`) it ends the window as soon as the stretch
/// under way is longer than the threshold.
///
/// A fixed clock counts stretches in steps — the steps strictly between two
/// steps with egress — exactly as the threshold (whole steps); a variable
/// clock in model time, from the end of a step with egress to the start of
/// the next one. Its name in results: `ClogWatch`.
#[derive(Debug, Clone)]
pub struct ClogWatch {
    threshold: Option<Span>,
    stop: bool,
    variable: bool,
    run: Watch,
}

#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
struct Watch {
    /// The last step with egress (the window's start before the first).
    last_egress: Mark,
    /// The longest stretch so far, in steps and in model time.
    longest_steps: u64,
    longest_time: f64,
}

/// What [`ClogWatch`] saw.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ClogTally {
    /// The longest stretch of measured steps without egress.
    pub longest_gap: u64,
    /// The same in model time (a model with a variable clock only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub longest_gap_time: Option<f64>,
    /// Whether it exceeds the threshold.
    pub clogged: bool,
}

impl ClogWatch {
    /// Its name in results.
    pub const NAME: &'static str = "ClogWatch";

    /// A watch with the clog threshold `threshold` (`None`: never clogged)
    /// that ends the window once clogged if `stop`.
    pub fn new(threshold: Option<Span>, stop: bool) -> Self {
        Self {
            threshold,
            stop,
            variable: false,
            run: Watch::default(),
        }
    }

    /// Whether a stretch of `steps` steps, `time` model time, is a clog.
    fn clogs(&self, steps: u64, time: f64) -> bool {
        self.threshold.is_some_and(|t| t.exceeded(steps, time))
    }
}

impl Monitor for ClogWatch {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn setup(&mut self, plan: &RunPlan) {
        self.variable = matches!(plan.clock, Clock::Variable { .. });
        self.run = Watch::default();
    }

    fn after_step(
        &mut self,
        events: &[Event],
        info: &StepInfo,
        _world: &mut World,
        _rng: &mut SimRng,
    ) -> Result<Verdict> {
        let w = &mut self.run;
        if super::egress_in(events) > 0 {
            w.longest_steps = w.longest_steps.max(info.step - w.last_egress.step - 1);
            w.longest_time = w.longest_time.max(info.start - w.last_egress.time);
            w.last_egress = info.mark();
            return Ok(Verdict::CONTINUE);
        }
        let (steps, time) = info.mark().since(w.last_egress);
        Ok(if self.stop && self.clogs(steps, time) {
            Verdict::END_WINDOW
        } else {
            Verdict::CONTINUE
        })
    }

    fn finish(&self, end: Mark) -> serde_json::Value {
        let (steps, time) = end.since(self.run.last_egress);
        let longest_steps = self.run.longest_steps.max(steps);
        let longest_time = self.run.longest_time.max(time);
        serde_json::json!(ClogTally {
            longest_gap: longest_steps,
            longest_gap_time: self.variable.then_some(longest_time),
            clogged: self.clogs(longest_steps, longest_time),
        })
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        checkpoint::save_state(&self.run)
    }

    fn restore_state(&mut self, state: serde_json::Value) -> Result<()> {
        self.run = checkpoint::load_state("monitor ClogWatch", state)?;
        Ok(())
    }
}
