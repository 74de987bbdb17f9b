//! The Tetris-like model's trial move (SPEC §2, paper Eqs. 1–2).

use discflow_core::error::positive;
use discflow_core::{
    DVec2, FieldError, MoveProposal, PluginInfo, PluginKind, SimRng, World, inventory, rng,
};
use serde::{Deserialize, Serialize};

/// Gaussian steps that never go up:
///
/// `dx = sigma * xi1`, `dy = -alpha * sigma * |xi2|`, with `xi1, xi2 ~ N(0, 1)`
/// drawn in that order. `sigma` sets the step size (paper: 0.05 d) and
/// `alpha` the driving strength toward the orifice (paper: 0.062 … 0.439).
/// The mean vertical step is `-alpha * sigma * sqrt(2/pi)`.
///
/// ```toml
/// proposal = { type = "GaussianTetris", sigma = 0.05, alpha = 0.333 }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GaussianTetris {
    /// Standard deviation of the horizontal step (units of d).
    #[serde(default = "default_sigma")]
    pub sigma: f64,
    /// Driving strength: the vertical step's scale is `alpha * sigma`.
    pub alpha: f64,
}

fn default_sigma() -> f64 {
    0.05
}

impl GaussianTetris {
    /// The step for two standard normal deviates.
    #[inline(always)]
    pub fn step(&self, xi1: f64, xi2: f64) -> DVec2 {
        DVec2::new(self.sigma * xi1, -self.alpha * self.sigma * xi2.abs())
    }
}

#[typetag::serde]
impl MoveProposal for GaussianTetris {
    #[inline(always)]
    fn propose(&mut self, _i: usize, _world: &World, rng: &mut SimRng) -> DVec2 {
        let xi1 = rng::normal(rng);
        let xi2 = rng::normal(rng);
        self.step(xi1, xi2)
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("sigma", self.sigma)?;
        positive("alpha", self.alpha)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Proposal,
        name: "GaussianTetris",
        summary: "Gaussian trial step, never upward: (sigma*xi1, -alpha*sigma*|xi2|) (SPEC §2)",
        example: "type = \"GaussianTetris\"\nsigma = 0.05   # optional, default 0.05\nalpha = 0.333",
    }
}
