//! Reinjection by a vertical shift (SPEC §3, molecular dynamics).

use discflow_core::error::finite;
use discflow_core::{
    DVec2, FieldError, PluginInfo, PluginKind, Reinjection, Scene, SimRng, World, inventory,
};
use serde::{Deserialize, Serialize};

/// A particle that left below the exit line `y_exit` comes back at
/// `y − y_exit + entry`, keeping `x` and its velocity. With the default
/// `entry` (the container's top border `L`) that is `y + L` for a hopper;
/// the `J_i` runs of SPEC §3 use `entry = 0.9 L` with the cut hopper
/// (`y − H + 0.9 L`). No overlap check: soft discs push each other apart.
///
/// ```toml
/// [reinjection]
/// type = "ShiftUp"
/// entry = 74.7   # optional, default: the container's top border
/// ```
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShiftUp {
    /// Height the exit line maps to; default the container's top.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub entry: Option<f64>,
    #[serde(skip)]
    shift: Option<f64>,
}

#[typetag::serde]
impl Reinjection for ShiftUp {
    fn validate(&self) -> Result<(), FieldError> {
        if let Some(e) = self.entry {
            finite("entry", e)?;
        }
        Ok(())
    }

    fn setup(&mut self, scene: &Scene) -> Result<(), FieldError> {
        let container = scene.container();
        let exit = container.and_then(|c| c.exit).unwrap_or(0.0);
        let entry = match (self.entry, container) {
            (Some(e), _) => e,
            (None, Some(c)) => c.top,
            (None, None) => {
                return Err(FieldError::new(
                    "entry",
                    "no container to take a default from; set it",
                ));
            }
        };
        if entry <= exit {
            return Err(FieldError::new(
                "entry",
                format!(
                    "{entry} is not above the exit line {exit}: particles would leave again at once"
                ),
            ));
        }
        self.shift = Some(entry - exit);
        Ok(())
    }

    fn reinject(&mut self, i: usize, world: &World, _rng: &mut SimRng) -> Option<DVec2> {
        let shift = self.shift.expect("ShiftUp::setup runs before reinject");
        Some(world.position(i) + DVec2::new(0.0, shift))
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Reinjection,
        name: "ShiftUp",
        summary: "move a particle that left up by (entry - exit line), keeping x and velocity (the MD default)",
        example: "type = \"ShiftUp\"\nentry = 74.7   # optional, default: the container's top border",
    }
}
