//! Hard-core acceptance: a move is accepted iff it overlaps nothing.

use discflow_core::{AcceptanceRule, DVec2, PluginInfo, PluginKind, SimRng, World, inventory};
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
    fn accept(
        &mut self,
        i: usize,
        _from: DVec2,
        to: DVec2,
        world: &World,
        _rng: &mut SimRng,
    ) -> bool {
        !world.overlaps(i, to)
    }

    #[inline(always)]
    fn accept_at(
        &mut self,
        i: usize,
        _from: DVec2,
        to: DVec2,
        cell: (i32, i32),
        world: &World,
        _rng: &mut SimRng,
    ) -> bool {
        !world.overlaps_at(i, to, cell)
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
