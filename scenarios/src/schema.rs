//! The scenario file: one system, how to run it, what to measure.
//!
//! ```toml
//! name = "paper-hopper"          # names the output folder results/<name>/
//! seed = 2026                    # every run's seed derives from it
//!
//! [[particles]]                  # one table per group; two groups: bidisperse
//! count = 2048
//! diameter = 1.0
//!
//! [placement]                    # optional, default: the model's (RandomSequential)
//! type = "RandomSequential"
//!
//! [[boundaries]]                 # the container and the obstacles
//! type = "Hopper"
//! height = 83.0
//! angle = 0.4325
//!
//! [model]
//! type = "MonteCarlo"
//! proposal = { type = "GaussianTetris", sigma = 0.05, alpha = 0.333 }
//!
//! [reinjection]                  # optional, default: the model's (TopWindow, W = L/2)
//! type = "TopWindow"
//!
//! [run]                          # optional, defaults below
//! warmup = 20000
//! measure = 100000
//! replicas = 1
//! clog_time = 10000            # model time without egress that marks a replica clogged
//! # checkpoint = 100000        # save the full state every 100000 cycles
//!
//! [unclog]                       # optional: break clogs and go on
//! after = 2000
//! perturbation = { type = "Shake", cycles = 20 }
//!
//! [[observers]]
//! type = "FlowRate"
//! ```

use discflow_core::{Boundary, Exit, Model, Observer, Perturbation, Placement, Reinjection};
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name: letters, digits, `-`, `_`, `.`; names the output folder.
    pub name: String,
    /// Free text.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// Scenario seed; a run's seed is derived from it, the sweep point and
    /// the replica.
    #[serde(default)]
    pub seed: u64,
    /// Particle groups.
    pub particles: Vec<ParticleGroup>,
    /// Initial state; default: the model's (RandomSequential for Monte
    /// Carlo, Lattice for molecular dynamics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub placement: Option<Box<dyn Placement>>,
    /// Container and obstacles.
    pub boundaries: Vec<Box<dyn Boundary>>,
    /// The dynamics.
    pub model: Box<dyn Model>,
    /// Where particles leave; default the container's exit line.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exit: Option<Box<dyn Exit>>,
    /// Where they come back; default: the model's (TopWindow for Monte
    /// Carlo, ShiftUp for molecular dynamics).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reinjection: Option<Box<dyn Reinjection>>,
    /// Windows, replicas, clogging.
    #[serde(default)]
    pub run: RunSettings,
    /// Break clogs on purpose and go on.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unclog: Option<UnclogSettings>,
    /// Measurements besides the built-in egress count. Each table may also
    /// set `every` (model time between observations), which the loader
    /// takes out before the observer reads its fields.
    #[serde(default)]
    pub observers: Vec<Box<dyn Observer>>,
}

/// `[[particles]]`: `count` discs of one diameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParticleGroup {
    /// How many.
    pub count: usize,
    /// Diameter (units of the reference disc).
    pub diameter: f64,
    /// Mass; default proportional to area, `diameter²`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<f64>,
}

/// `[run]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSettings {
    /// Warm-up, in model time (cycles for Monte Carlo).
    #[serde(default = "default_warmup")]
    pub warmup: f64,
    /// Measurement window, in model time.
    #[serde(default = "default_measure")]
    pub measure: f64,
    /// Independent replicas (different seeds) per point.
    #[serde(default = "default_replicas")]
    pub replicas: u32,
    /// A measured stretch longer than this without egress marks a replica
    /// clogged (SPEC §2); model time (cycles in Monte Carlo).
    #[serde(default = "default_clog")]
    pub clog_time: f64,
    /// Stop a replica as soon as it is clogged.
    #[serde(default)]
    pub stop_when_clogged: bool,
    /// Save each replica's full state every this much model time (cycles in
    /// Monte Carlo), so that a killed run resumes from there; default: only
    /// when interrupted (Ctrl-C).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub checkpoint: Option<f64>,
}

/// `[unclog]`: when the flow has stopped for `after` model time, run
/// `perturbation` and go on; with `max`, end the window after that many.
///
/// ```toml
/// [unclog]
/// after = 2000.0                                  # model time without egress
/// max = 50                                        # optional
/// perturbation = { type = "Shake", cycles = 20 }  # Monte Carlo; MD: type = "Kick"
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct UnclogSettings {
    /// Model time without egress (or since the last perturbation) after
    /// which the perturbation runs.
    pub after: f64,
    /// End the measurement window after this many perturbations.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<u64>,
    /// What breaks the clog.
    pub perturbation: Box<dyn Perturbation>,
}

fn default_warmup() -> f64 {
    20_000.0
}
fn default_measure() -> f64 {
    100_000.0
}
fn default_replicas() -> u32 {
    1
}
fn default_clog() -> f64 {
    10_000.0
}

impl Default for RunSettings {
    fn default() -> Self {
        Self {
            warmup: default_warmup(),
            measure: default_measure(),
            replicas: default_replicas(),
            clog_time: default_clog(),
            stop_when_clogged: false,
            checkpoint: None,
        }
    }
}
