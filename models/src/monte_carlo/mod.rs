//! The Monte Carlo model of SPEC §2: its configuration ([`MonteCarlo`]),
//! the position-update cycle ([`MonteCarloDynamics`]) and the registry of
//! monomorphised cycles ([`MonteCarloKernel`], [`crate::monte_carlo_kernel!`]).

mod cycle;
mod kernel;

pub use cycle::MonteCarloDynamics;
pub use kernel::MonteCarloKernel;

use discflow_core::{
    AcceptanceRule, Clock, Dynamics, FieldError, Model, ModelInfo, MoveProposal, PluginInfo,
    PluginKind, Recycler, Result, World, inventory,
};
use serde::{Deserialize, Serialize};

use crate::HardCore;

/// The Monte Carlo model: every cycle, each particle in a fresh random order
/// gets one trial move from `proposal`, kept if `acceptance` agrees.
///
/// ```toml
/// [model]
/// type = "MonteCarlo"
/// proposal = { type = "GaussianTetris", sigma = 0.05, alpha = 0.333 }
/// acceptance = { type = "HardCore" }   # optional: HardCore is the default
/// ```
///
/// `run.warmup` and `run.measure` count position-update cycles. A
/// (proposal, acceptance) pair registered with [`crate::monte_carlo_kernel!`]
/// runs in a loop compiled for it; any other pair runs through the same
/// loop with virtual calls to the proposal and the rule on every trial.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// The trial move.
    pub proposal: Box<dyn MoveProposal>,
    /// The acceptance rule.
    #[serde(default = "hard_core")]
    pub acceptance: Box<dyn AcceptanceRule>,
}

fn hard_core() -> Box<dyn AcceptanceRule> {
    Box::new(HardCore {})
}

#[typetag::serde]
impl Model for MonteCarlo {
    fn validate(&self) -> Result<(), FieldError> {
        self.proposal.validate().map_err(|e| e.within("proposal"))?;
        self.acceptance
            .validate()
            .map_err(|e| e.within("acceptance"))
    }

    fn info(&self) -> ModelInfo {
        ModelInfo {
            time_unit: "cycle",
            steps: "cycles",
            work: "trial moves",
            inertial: false,
            on_sites: false,
            free_hops: false,
            time_step: None,
            default_placement: "RandomSequential",
            default_reinjection: "TopWindow",
        }
    }

    fn steps(&self, duration: f64) -> Result<u64, String> {
        whole_cycles(duration)
    }

    fn clock(&self) -> Clock {
        Clock::Fixed(1.0)
    }

    fn columns(&self) -> Vec<discflow_core::columns::ColumnSpec> {
        vec![crate::tetris_counters::STREAK]
    }

    fn build(&self, _world: &World, recycler: Recycler) -> Result<Box<dyn Dynamics>> {
        Ok(kernel::build(self, recycler))
    }

    fn notes(&self) -> Vec<String> {
        if self.is_compiled() {
            return Vec::new();
        }
        let (p, a) = (self.proposal.typetag_name(), self.acceptance.typetag_name());
        vec![format!(
            "the pair ({p}, {a}) has no compiled Monte Carlo kernel: it runs through virtual calls on every trial (about 5% slower); \
             register it with `discflow_models::monte_carlo_kernel!({p}, {a});` in the crate that defines them"
        )]
    }
}

/// `duration` as a whole number of cycles (what a model counting cycles
/// accepts as a duration).
pub(crate) fn whole_cycles(duration: f64) -> Result<u64, String> {
    if duration.is_finite() && duration >= 0.0 && duration.fract() == 0.0 {
        Ok(duration as u64)
    } else {
        Err(format!(
            "the Monte Carlo model counts position-update cycles: expected a whole number >= 0, got {duration}"
        ))
    }
}

impl MonteCarlo {
    /// Whether a registered kernel runs this (proposal, acceptance) pair in
    /// a loop compiled for it ([`crate::monte_carlo_kernel!`]).
    pub fn is_compiled(&self) -> bool {
        kernel::registered(self)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Model,
        name: "MonteCarlo",
        summary: "Tetris-like position-update cycles: one trial move per particle per cycle, random order (SPEC §2)",
        example: "type = \"MonteCarlo\"\nproposal = { type = \"GaussianTetris\", sigma = 0.05, alpha = 0.333 }\nacceptance = { type = \"HardCore\" }   # optional, default HardCore",
    }
}
