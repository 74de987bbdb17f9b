//! An exit line.

use discflow_core::error::finite;
use discflow_core::{DVec2, Exit, FieldError, PluginInfo, PluginKind, inventory};
use serde::{Deserialize, Serialize};

/// A particle has left when its centre is below `y`.
///
/// Scenarios rarely need it: without `[exit]` the container's own exit line
/// is used (`y = 0` for a hopper, the cut for a cut hopper).
///
/// ```toml
/// [exit]
/// type = "BelowLine"
/// y = 0.0
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BelowLine {
    /// Height of the line.
    pub y: f64,
}

#[typetag::serde]
impl Exit for BelowLine {
    fn has_left(&self, p: DVec2) -> bool {
        p.y < self.y
    }

    fn below(&self) -> Option<f64> {
        Some(self.y)
    }

    fn validate(&self) -> Result<(), FieldError> {
        finite("y", self.y)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Exit,
        name: "BelowLine",
        summary: "a particle has left when its centre is below y (default: the container's exit line)",
        example: "type = \"BelowLine\"\ny = 0.0",
    }
}
