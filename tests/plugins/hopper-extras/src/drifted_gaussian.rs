//! A move rule: Gaussian steps with a downward drift.

use discflow_core::error::{non_negative, positive};
use discflow_core::{
    DVec2, FieldError, MoveProposal, PluginInfo, PluginKind, SimRng, World, inventory, rng,
};
use serde::{Deserialize, Serialize};

/// `(sigma ξ1, sigma ξ2 - drift)` with `ξ1, ξ2 ~ N(0, 1)`: unlike the
/// Tetris step, a disc may also move up, against the drift.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DriftedGaussian {
    /// Standard deviation of each component.
    pub sigma: f64,
    /// Mean downward step.
    pub drift: f64,
}

#[typetag::serde]
impl MoveProposal for DriftedGaussian {
    #[inline(always)]
    fn propose(&mut self, _i: usize, _world: &World, rng: &mut SimRng) -> DVec2 {
        let xi1 = rng::normal(rng);
        let xi2 = rng::normal(rng);
        DVec2::new(self.sigma * xi1, self.sigma * xi2 - self.drift)
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("sigma", self.sigma)?;
        non_negative("drift", self.drift)
    }
}

// compiled together with the built-in hard-core acceptance
discflow_models::monte_carlo_kernel!(DriftedGaussian, discflow_models::HardCore);

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Proposal,
        name: "DriftedGaussian",
        summary: "example user plugin: Gaussian steps (up too) with a downward drift",
        example: "type = \"DriftedGaussian\"\nsigma = 0.05\ndrift = 0.01",
    }
}
