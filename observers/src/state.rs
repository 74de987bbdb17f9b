//! Checkpointing helpers: an observer's partial result as JSON and back.

use discflow_core::{Error, Result, serde_json};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// Serialises a partial result for [`discflow_core::Observer::save_state`].
pub fn save<T: Serialize>(state: &T) -> Result<serde_json::Value> {
    serde_json::to_value(state).map_err(|e| Error::Run {
        step: 0,
        message: format!("checkpoint: {e}"),
    })
}

/// Reads back what [`save`] wrote.
pub fn load<T: DeserializeOwned>(name: &str, state: serde_json::Value) -> Result<T> {
    serde_json::from_value(state).map_err(|e| Error::Run {
        step: 0,
        message: format!("checkpoint: the saved state of observer {name} does not fit: {e}"),
    })
}
