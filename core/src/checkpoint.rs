//! A replica's full state, to stop it and continue it later with the same
//! results, byte for byte, as if it had never stopped.
//!
//! What is saved: the engine's own counters ([`RunState`]), the dynamics'
//! random generator, the particles' positions, velocities, states and
//! the model's columns, the dynamics' per-replica state ([`crate::Dynamics::save_state`])
//! each monitor's tally ([`crate::monitor::Monitor::save_state`]) and each
//! observer's partial result ([`crate::Observer::save_state`]).
//! What is not saved because it is rebuilt from the scenario and the seed:
//! the scene, the diameters, masses and groups, the neighbour grid (its
//! order inside a cell never changes an outcome: overlap tests are yes/no,
//! and the Verlet list sorts its rows).

use glam::DVec2;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

use crate::engine::Phase;
use crate::particles::{ParticleState, Particles};
use crate::rng::SimRng;

/// The engine's own progress through a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// The window being run.
    pub phase: Phase,
    /// Steps done in that window.
    pub done: u64,
    /// The model time the window's steps reported, summed (the window's
    /// time for a variable clock; a fixed clock counts steps instead).
    #[serde(default, skip_serializing_if = "is_zero_time")]
    pub summed: f64,
    /// Steps the warm-up took (in the measurement window).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub warmup_steps: u64,
    /// Model time the warm-up took (in the measurement window).
    #[serde(default, skip_serializing_if = "is_zero_time")]
    pub warmup_time: f64,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

fn is_zero_time(v: &f64) -> bool {
    *v == 0.0
}

impl Default for RunState {
    fn default() -> Self {
        Self {
            phase: Phase::Warmup,
            done: 0,
            summed: 0.0,
            warmup_steps: 0,
            warmup_time: 0.0,
        }
    }
}

/// The mutable part of the particle store.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParticleSnapshot {
    /// Centre positions.
    pub position: Vec<DVec2>,
    /// Velocities.
    pub velocity: Vec<DVec2>,
    /// Active or waiting.
    pub state: Vec<ParticleState>,
    /// The model's integer columns, by name.
    pub columns: std::collections::BTreeMap<String, Vec<i64>>,
    /// The model's real columns, by name (absent for a model with none).
    #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
    pub reals: std::collections::BTreeMap<String, Vec<f64>>,
}

impl ParticleSnapshot {
    /// The mutable part of `p`.
    pub fn of(p: &Particles) -> Self {
        Self {
            position: p.position.clone(),
            velocity: p.velocity.clone(),
            state: p.state.clone(),
            columns: p.columns.snapshot(),
            reals: p.columns.snapshot_reals(),
        }
    }
}

/// Everything needed to continue a replica.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Checkpoint {
    /// Where the run is.
    pub run: RunState,
    /// The dynamics' random generator.
    pub rng: SimRng,
    /// The particles.
    pub particles: ParticleSnapshot,
    /// The dynamics' own state.
    pub dynamics: serde_json::Value,
    /// Each monitor's tally, in order (empty during the warm-up).
    #[serde(default)]
    pub monitors: Vec<serde_json::Value>,
    /// Each observer's partial result, in scenario order (empty during the
    /// warm-up, when observers have not started).
    pub observers: Vec<serde_json::Value>,
}

impl Checkpoint {
    /// Steps done since the start of the run, warm-up included.
    pub fn steps_done(&self) -> u64 {
        match self.run.phase {
            Phase::Warmup => self.run.done,
            Phase::Measure => self.run.warmup_steps + self.run.done,
        }
    }
}

/// Serialises a plugin's per-replica state for a checkpoint (for
/// `Dynamics::save_state` and `Observer::save_state`).
pub fn save_state<T: Serialize>(state: &T) -> Result<serde_json::Value> {
    serde_json::to_value(state).map_err(|e| mismatch(format!("cannot save the state: {e}")))
}

/// Reads back what [`save_state`] wrote; `what` names the plugin in the
/// error ("observer FlowRate").
pub fn load_state<T: DeserializeOwned>(what: &str, state: serde_json::Value) -> Result<T> {
    serde_json::from_value(state)
        .map_err(|e| mismatch(format!("the saved state of {what} does not fit: {e}")))
}

/// A checkpoint that does not fit the scenario it is restored into.
pub fn mismatch(message: impl std::fmt::Display) -> Error {
    Error::Run {
        step: 0,
        message: format!("checkpoint: {message}"),
    }
}
