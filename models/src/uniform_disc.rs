//! Trial moves uniform in a disc (the standard hard-disc Monte Carlo move).

use discflow_core::error::positive;
use discflow_core::{
    DVec2, FieldError, MoveProposal, PluginInfo, PluginKind, SimRng, World, inventory, rng,
};
use serde::{Deserialize, Serialize};

/// A displacement uniform in the disc of radius `radius`, no drift (the
/// `Translate` move of hard-particle Monte Carlo codes). Drawn by rejection
/// from the enclosing square: on average 4/π draws, each giving both
/// coordinates (32 bits each).
///
/// ```toml
/// proposal = { type = "UniformDisc", radius = 0.05 }
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UniformDisc {
    /// Largest step.
    pub radius: f64,
}

#[typetag::serde]
impl MoveProposal for UniformDisc {
    #[inline(always)]
    fn propose(&mut self, _i: usize, _world: &World, rng: &mut SimRng) -> DVec2 {
        loop {
            let (u, v) = rng::uniform_pair(rng);
            let d = DVec2::new(2.0 * u - 1.0, 2.0 * v - 1.0);
            if d.length_squared() <= 1.0 {
                return d * self.radius;
            }
        }
    }

    fn validate(&self) -> Result<(), FieldError> {
        positive("radius", self.radius)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Proposal,
        name: "UniformDisc",
        summary: "displacement uniform in a disc of the given radius, no drift (hard-disc benchmarks)",
        example: "type = \"UniformDisc\"\nradius = 0.05",
    }
}
