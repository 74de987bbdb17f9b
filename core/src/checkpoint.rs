//! A replica's full state, to stop it and continue it later with the same
//! results, byte for byte, as if it had never stopped.
//!
//! What is saved: the engine's own counters ([`RunState`]), the dynamics'
//! random generator, the particles' positions, velocities, counters and
//! states, the dynamics' per-replica state ([`crate::Dynamics::save_state`])
//! and each observer's partial result ([`crate::Observer::save_state`]).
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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunState {
    /// The window being run.
    pub phase: Phase,
    /// Steps done in that window.
    pub done: u64,
    /// Particles that left in the measurement window so far.
    pub egress: u64,
    /// The measured step of the last egress (0: none yet).
    pub last_egress: u64,
    /// The longest stretch without egress so far.
    pub longest_gap: u64,
    /// Perturbations run so far (`[unclog]`).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub unclogs: u64,
    /// The measured step of the last one (0: none yet).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub last_unclog: u64,
}

fn is_zero(v: &u64) -> bool {
    *v == 0
}

impl Default for RunState {
    fn default() -> Self {
        Self {
            phase: Phase::Warmup,
            done: 0,
            egress: 0,
            last_egress: 0,
            longest_gap: 0,
            unclogs: 0,
            last_unclog: 0,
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
    /// The Tetris counters.
    pub streak: Vec<i64>,
    /// Active or waiting.
    pub state: Vec<ParticleState>,
}

impl ParticleSnapshot {
    /// The mutable part of `p`.
    pub fn of(p: &Particles) -> Self {
        Self {
            position: p.position.clone(),
            velocity: p.velocity.clone(),
            streak: p.streak.clone(),
            state: p.state.clone(),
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
    /// Each observer's partial result, in scenario order (empty during the
    /// warm-up, when observers have not started).
    pub observers: Vec<serde_json::Value>,
}

impl Checkpoint {
    /// Steps done since the start of the run, warm-up included.
    pub fn steps_done(&self, warmup: u64) -> u64 {
        match self.run.phase {
            Phase::Warmup => self.run.done,
            Phase::Measure => warmup + self.run.done,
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
