//! Counting what leaves.

use discflow_core::clock::Mark;
use discflow_core::monitor::{Monitor, Verdict};
use discflow_core::{Event, Result, RunPlan, SimRng, StepInfo, World, checkpoint};
use serde::{Deserialize, Serialize};

/// Counts the particles that leave during the measurement window — every
/// one, also when several leave in one step. Its name in results:
/// `EgressCount`.
#[derive(Debug, Clone, Default)]
pub struct EgressCount {
    egress: u64,
}

/// What [`EgressCount`] counted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EgressTally {
    /// Particles that left.
    pub egress: u64,
}

impl EgressCount {
    /// Its name in results.
    pub const NAME: &'static str = "EgressCount";
}

impl Monitor for EgressCount {
    fn name(&self) -> &'static str {
        Self::NAME
    }

    fn setup(&mut self, _plan: &RunPlan) {
        self.egress = 0;
    }

    fn after_step(
        &mut self,
        events: &[Event],
        _info: &StepInfo,
        _world: &mut World,
        _rng: &mut SimRng,
    ) -> Result<Verdict> {
        self.egress += super::egress_in(events);
        Ok(Verdict::CONTINUE)
    }

    fn finish(&self, _end: Mark) -> serde_json::Value {
        serde_json::json!(EgressTally {
            egress: self.egress
        })
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        checkpoint::save_state(&self.egress)
    }

    fn restore_state(&mut self, state: serde_json::Value) -> Result<()> {
        self.egress = checkpoint::load_state("monitor EgressCount", state)?;
        Ok(())
    }
}
