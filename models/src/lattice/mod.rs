//! The lattice family: particles on the sites of a square or triangular
//! lattice rasterised from the scenario's boundaries, one at most on each
//! site (exclusion), moving by hops to neighbouring sites.
//!
//! - [`geometry`]: the lattices and their rasterisation ([`RasterLattice`]);
//! - [`LatticeMonteCarlo`]: the host model — a hop proposal
//!   ([`discflow_core::HopProposal`]: [`Hops`], [`TetrisHops`], or a
//!   user's) and a hop rule ([`discflow_core::HopRule`]: [`Exclusion`], or
//!   a user's), random sequential cycles or continuous time;
//! - [`LatticeTetris`]: the lattice analogue of the paper's model;
//! - [`VoidModel`]: the void model of Mullins and of Caram & Hong;
//! - [`KobAndersen`]: the Kob–Andersen lattice gas under a field;
//! - [`TetrisCompaction`]: the Tetris compaction model under tapping;
//! - [`LatticeShake`]: `[unclog]`'s perturbation for lattice models,
//!   undriven hops near the orifice;
//! - [`RandomSites`]: the initial state, distinct open sites drawn
//!   uniformly; [`FillSites`]: the container filled from the bottom up.
//!
//! A lattice model's world is on sites ([`discflow_core::sites`]): the
//! reinjection rules, observers and tools that work on discs work here
//! through the same calls, positions being the centres of the sites.

mod compaction;
mod dynamics;
pub mod geometry;
pub mod hops;
mod kernel;
mod kob_andersen;
mod placement;
mod shake;
mod tetris;
mod void_model;

use std::sync::{Arc, OnceLock};

pub use compaction::TetrisCompaction;
pub use dynamics::{DESCENT, HOPS, LatticeDynamics, Time};
pub use geometry::{LatticeKind, RasterLattice};
pub use hops::{Exclusion, Hops, TetrisHops, WeightTable};
pub use kernel::LatticeKernel;
pub use kob_andersen::{KobAndersen, KobAndersenRule};
pub use placement::{FillSites, Outside, RandomSites};
pub use shake::LatticeShake;
pub use tetris::LatticeTetris;
pub use void_model::VoidModel;

use discflow_core::columns::{ColumnKind, ColumnSpec, View};
use discflow_core::error::positive;
use discflow_core::hop::{HopProposal, HopRule};
use discflow_core::{
    Clock, Dynamics, Error, ExitRule, FieldError, Model, ModelInfo, PluginInfo, PluginKind,
    Recycler, Result, Scene, SiteSet, World, inventory,
};
use serde::{Deserialize, Serialize};

/// The lattice Monte Carlo model: every cycle each particle in a fresh
/// random order (or, in continuous time, each particle at rate 1) tries one
/// hop from `proposal`, which happens if `acceptance` agrees. The Tetris
/// counters `n_hit`, `n_no_hit` are kept as in the disc model (a proposal
/// that says "stay" leaves them as they are); with `count_hops`, each
/// particle's accepted hops and the rows it descended, net (columns `hops`,
/// `descent`): currents.
///
/// ```toml
/// [model]
/// type = "LatticeMonteCarlo"
/// lattice = "triangular"          # or "square"; default triangular
/// spacing = 1.0                   # default 1 (the particles' diameter)
/// time = "cycles"                 # or "continuous"
/// proposal = { type = "TetrisHops", down = 1.0, side = 0.5 }
/// acceptance = { type = "Exclusion" }   # optional: the default
/// ```
///
/// In continuous time a step is a slice of `slice` model time (default 1)
/// in which the attempts fall at exponential waiting times; slicing changes
/// nothing (waiting times are memoryless). With `entry_rate`, particles that
/// leave wait outside and come back one at a time at that rate, first come
/// first served (a reservoir: the entry rate of an open TASEP).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeMonteCarlo {
    /// Square or triangular.
    #[serde(default)]
    pub lattice: LatticeKind,
    /// The distance between neighbouring sites.
    #[serde(default = "one")]
    pub spacing: f64,
    /// Random sequential cycles or continuous time.
    #[serde(default)]
    pub time: Time,
    /// Continuous time: the model time of one step.
    #[serde(default = "one", skip_serializing_if = "is_one")]
    pub slice: f64,
    /// Continuous time: the rate at which particles waiting outside come
    /// back (default: at once, as in the disc models).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub entry_rate: Option<f64>,
    /// Keep each particle's accepted hops and net rows descended (columns
    /// `hops`, `descent`).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub count_hops: bool,
    /// The hop each particle tries.
    pub proposal: Box<dyn HopProposal>,
    /// Whether it happens.
    #[serde(default = "exclusion")]
    pub acceptance: Box<dyn HopRule>,
    /// The lattice rasterised for this scenario, once ([`Model::sites`]).
    #[serde(skip)]
    raster: Arc<OnceLock<Arc<RasterLattice>>>,
}

fn one() -> f64 {
    1.0
}

fn is_one(v: &f64) -> bool {
    *v == 1.0
}

fn exclusion() -> Box<dyn HopRule> {
    Box::new(Exclusion::default())
}

/// The columns of accepted hops and of rows descended.
const HOPS_COLUMN: ColumnSpec = ColumnSpec {
    name: HOPS,
    summary: "the hops a particle made (a hop out through an exit counts)",
    kind: ColumnKind::Integer,
    views: &[] as &[View],
};
const DESCENT_COLUMN: ColumnSpec = ColumnSpec {
    name: DESCENT,
    summary: "the rows a particle moved down, net (minus the rows it moved up)",
    kind: ColumnKind::Integer,
    views: &[] as &[View],
};

impl LatticeMonteCarlo {
    /// The host of a named model: its lattice, timing and plugins.
    #[allow(clippy::too_many_arguments)]
    pub fn host(
        lattice: LatticeKind,
        spacing: f64,
        time: Time,
        slice: f64,
        entry_rate: Option<f64>,
        proposal: Box<dyn HopProposal>,
        acceptance: Box<dyn HopRule>,
        raster: Arc<OnceLock<Arc<RasterLattice>>>,
    ) -> Self {
        Self {
            lattice,
            spacing,
            time,
            slice,
            entry_rate,
            count_hops: false,
            proposal,
            acceptance,
            raster,
        }
    }

    /// Whether a registered kernel runs this (proposal, rule) pair in a
    /// step compiled for it ([`crate::lattice_kernel!`]).
    pub fn is_compiled(&self) -> bool {
        kernel::registered(self)
    }

    /// The lattice of `scene`, rasterised once.
    fn raster(&self, scene: &Scene, exit: &ExitRule) -> Result<Arc<RasterLattice>, FieldError> {
        if let Some(r) = self.raster.get() {
            return Ok(r.clone());
        }
        let r = Arc::new(RasterLattice::rasterise(
            self.lattice,
            self.spacing,
            scene,
            exit,
        )?);
        if !matches!(exit, ExitRule::Never) && r.exit_sites() == 0 {
            return Err(FieldError::new(
                "spacing",
                format!(
                    "no site of the {} lattice of spacing {} leads out of the system: the exit (the orifice) is narrower than one site",
                    self.lattice.name(),
                    self.spacing
                ),
            ));
        }
        let _ = self.raster.set(r.clone());
        Ok(r)
    }
}

#[typetag::serde]
impl Model for LatticeMonteCarlo {
    fn validate(&self) -> Result<(), FieldError> {
        positive("spacing", self.spacing)?;
        if !self.spacing.is_finite() {
            return Err(FieldError::new("spacing", "expected a finite spacing"));
        }
        positive("slice", self.slice)?;
        if let Some(e) = self.entry_rate {
            positive("entry_rate", e)?;
            if self.time != Time::Continuous {
                return Err(FieldError::new(
                    "entry_rate",
                    "a rate of entry needs continuous time: set time = \"continuous\"",
                ));
            }
        }
        if self.slice != 1.0 && self.time != Time::Continuous {
            return Err(FieldError::new(
                "slice",
                "a slice of model time is a step of continuous time: set time = \"continuous\", or leave slice out",
            ));
        }
        let directions = self.lattice.directions();
        self.proposal
            .validate()
            .and_then(|()| self.proposal.validate_for(directions))
            .map_err(|e| e.within("proposal"))?;
        self.acceptance
            .validate()
            .and_then(|()| self.acceptance.validate_for(directions))
            .map_err(|e| e.within("acceptance"))
    }

    fn info(&self) -> ModelInfo {
        let continuous = self.time == Time::Continuous;
        ModelInfo {
            time_unit: if continuous { "time unit" } else { "cycle" },
            steps: if continuous { "steps" } else { "cycles" },
            work: "attempted hops",
            inertial: false,
            on_sites: true,
            free_hops: true,
            time_step: None,
            default_placement: "RandomSites",
            default_reinjection: "TopWindow",
        }
    }

    fn clock(&self) -> Clock {
        match self.time {
            Time::Cycles => Clock::Fixed(1.0),
            Time::Continuous => Clock::Fixed(self.slice),
        }
    }

    fn steps(&self, duration: f64) -> Result<u64, String> {
        match self.time {
            Time::Cycles => crate::monte_carlo::whole_cycles(duration),
            Time::Continuous => {
                let steps = duration / self.slice;
                let whole = steps.round();
                if duration.is_finite()
                    && duration >= 0.0
                    && (steps - whole).abs() <= 1e-6 * whole.max(1.0)
                {
                    Ok(whole as u64)
                } else {
                    Err(format!(
                        "continuous time runs in slices of {}: expected a multiple of it (>= 0), got {duration}",
                        self.slice
                    ))
                }
            }
        }
    }

    fn cell_size(&self, _max_diameter: f64) -> f64 {
        // only the boundary pieces near each site are listed: small cells
        // let a periodic ring one site high have the three a side it needs
        self.spacing / 3.0
    }

    fn columns(&self) -> Vec<ColumnSpec> {
        let mut c = vec![crate::tetris_counters::STREAK];
        if self.count_hops {
            c.push(HOPS_COLUMN);
            c.push(DESCENT_COLUMN);
        }
        c
    }

    fn sites(
        &self,
        scene: &Scene,
        exit: &ExitRule,
    ) -> Result<Option<Arc<dyn SiteSet>>, FieldError> {
        let r: Arc<dyn SiteSet> = self.raster(scene, exit)?;
        Ok(Some(r))
    }

    fn build(&self, world: &World, recycler: Recycler) -> Result<Box<dyn Dynamics>> {
        let lattice = match self.raster.get() {
            Some(r) => r.clone(),
            None => self.raster(world.scene(), recycler.exit())?,
        };
        if world.sites().is_none() {
            return Err(Error::Run {
                step: 0,
                message: "a lattice model runs on a world on sites (World::on_sites)".to_string(),
            });
        }
        Ok(kernel::build(self, recycler, lattice))
    }

    fn notes(&self) -> Vec<String> {
        if self.is_compiled() {
            return Vec::new();
        }
        let (p, r) = (self.proposal.typetag_name(), self.acceptance.typetag_name());
        vec![format!(
            "the pair ({p}, {r}) has no compiled lattice kernel: it runs through virtual calls on every hop; \
             register it with `discflow_models::lattice_kernel!({p}, {r});` in the crate that defines them"
        )]
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Model,
        name: "LatticeMonteCarlo",
        summary: "particles on a square or triangular lattice rasterised from the boundaries, hops from a proposal and a rule; cycles or continuous time",
        example: "type = \"LatticeMonteCarlo\"\nlattice = \"triangular\"   # or \"square\"\nspacing = 1.0\ntime = \"cycles\"   # or \"continuous\"\nproposal = { type = \"TetrisHops\", down = 1.0, side = 0.5 }\nacceptance = { type = \"Exclusion\" }   # optional, the default",
    }
}
