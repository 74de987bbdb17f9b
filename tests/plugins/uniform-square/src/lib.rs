//! A user's own move rule, in its own crate: trial steps uniform in a
//! square, with a downward drift. Nothing in discflow changes to use it —
//! a scenario names it (`proposal = { type = "UniformSquare", ... }`) once
//! this crate is linked into the program.
//!
//! This is the crate the README's "Write your own move rule" walks through.
//! The last line registers the Monte Carlo cycle compiled for this rule
//! with the built-in hard-core acceptance, so that it runs as fast as the
//! built-in rules.

use discflow_core::error::{non_negative, positive};
use discflow_core::{DVec2, FieldError, MoveProposal, PluginInfo, PluginKind, SimRng, World, rng};
use serde::{Deserialize, Serialize};

/// Steps uniform in `[-half, half]²`, shifted down by `drift`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformSquare {
    /// Half the side of the square.
    pub half: f64,
    /// Downward shift of every step (0: no drift).
    #[serde(default)]
    pub drift: f64,
}

#[typetag::serde]
impl MoveProposal for UniformSquare {
    fn propose(&mut self, _i: usize, _world: &World, rng: &mut SimRng) -> DVec2 {
        let dx = rng::uniform_in(rng, -self.half, self.half);
        let dy = rng::uniform_in(rng, -self.half, self.half) - self.drift;
        DVec2::new(dx, dy)
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("half", self.half)?;
        non_negative("drift", self.drift)
    }
}

discflow_core::inventory::submit! {
    PluginInfo {
        kind: PluginKind::Proposal,
        name: "UniformSquare",
        summary: "example user plugin: uniform steps in a square with a downward drift",
        example: "type = \"UniformSquare\"\nhalf = 0.05\ndrift = 0.01   # optional",
    }
}

// The cycle compiled for (UniformSquare, HardCore): built-in speed.
discflow_models::monte_carlo_kernel!(UniformSquare, discflow_models::HardCore);
