//! Hard-core acceptance: a move is accepted iff it overlaps nothing.

use discflow_core::{AcceptanceRule, PluginInfo, PluginKind, SimRng, Trial, World, inventory};
use serde::{Deserialize, Serialize};

/// Accepts a trial position iff the disc there overlaps no other disc, wall
/// or obstacle (SPEC §1 overlap rule, SPEC §2.3).
///
/// ```toml
/// acceptance = { type = "HardCore" }
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HardCore {}

#[typetag::serde]
impl AcceptanceRule for HardCore {
    #[inline(always)]
    fn accept(&mut self, trial: &Trial, world: &World, _rng: &mut SimRng) -> bool {
        !world.trial_overlaps(trial)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Acceptance,
        name: "HardCore",
        summary: "accept a trial move iff the disc overlaps nothing (the default)",
        example: "type = \"HardCore\"",
    }
}
