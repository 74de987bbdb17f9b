//! The lattice Tetris model (SPEC §6): the paper's model on a lattice.

use std::sync::{Arc, OnceLock};

use discflow_core::columns::ColumnSpec;
use discflow_core::{
    Clock, Dynamics, ExitRule, FieldError, Model, ModelInfo, PluginInfo, PluginKind, Recycler,
    Result, Scene, SiteSet, World, inventory,
};
use serde::{Deserialize, Serialize};

use super::{Exclusion, LatticeKind, LatticeMonteCarlo, RasterLattice, TetrisHops, Time};

/// The lattice analogue of the paper's Tetris-like model: each cycle, every
/// particle in a fresh random order draws one hop — never upward — from the
/// weights `down` (straight down on the square lattice, each of the two
/// neighbours below on the triangular one), `diagonal` (each down-diagonal,
/// square lattice), `side` (each of left and right) and `stay`, normalised
/// over the moves the lattice has; the hop happens if the target site is
/// open and empty, or an exit (egress). The counters `n_hit`, `n_no_hit`
/// follow the disc model's rule; a particle that leaves comes back by the
/// scenario's reinjection (by default a site drawn uniformly among the free
/// sites of the highest row within `|x| <= L/4`; when all are taken it
/// waits, first come first served) and does not move again in that cycle.
/// It is `LatticeMonteCarlo` with `TetrisHops` and `Exclusion`; `time =
/// "continuous"` gives the same hops at rate 1.
///
/// ```toml
/// [model]
/// type = "LatticeTetris"
/// lattice = "triangular"   # or "square"
/// down = 1.0
/// side = 0.5
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatticeTetris {
    /// Square or triangular.
    #[serde(default)]
    pub lattice: LatticeKind,
    /// The distance between neighbouring sites.
    #[serde(default = "one")]
    pub spacing: f64,
    /// Weight of each move down.
    #[serde(default = "one")]
    pub down: f64,
    /// Weight of each down-diagonal move (square lattice).
    #[serde(default)]
    pub diagonal: f64,
    /// Weight of each sideways move.
    #[serde(default = "one")]
    pub side: f64,
    /// Weight of trying no move.
    #[serde(default)]
    pub stay: f64,
    /// Random sequential cycles or continuous time.
    #[serde(default)]
    pub time: Time,
    #[serde(skip)]
    raster: Arc<OnceLock<Arc<RasterLattice>>>,
}

fn one() -> f64 {
    1.0
}

impl LatticeTetris {
    /// The model it is: `LatticeMonteCarlo` with its hops and exclusion.
    pub fn host(&self) -> LatticeMonteCarlo {
        let hops = TetrisHops::new(self.down, self.diagonal, self.side, self.stay);
        LatticeMonteCarlo::host(
            self.lattice,
            self.spacing,
            self.time,
            1.0,
            None,
            Box::new(hops),
            Box::new(Exclusion::default()),
            self.raster.clone(),
        )
    }
}

/// Errors of the host's proposal are this model's own fields.
fn own_field(e: FieldError) -> FieldError {
    match e.field.strip_prefix("proposal.") {
        Some(f) => FieldError::new(f, e.message),
        None => e,
    }
}

#[typetag::serde]
impl Model for LatticeTetris {
    fn validate(&self) -> Result<(), FieldError> {
        self.host().validate().map_err(own_field)
    }
    fn info(&self) -> ModelInfo {
        self.host().info()
    }
    fn clock(&self) -> Clock {
        self.host().clock()
    }
    fn steps(&self, duration: f64) -> Result<u64, String> {
        self.host().steps(duration)
    }
    fn columns(&self) -> Vec<ColumnSpec> {
        self.host().columns()
    }
    fn cell_size(&self, max_diameter: f64) -> f64 {
        self.host().cell_size(max_diameter)
    }
    fn sites(
        &self,
        scene: &Scene,
        exit: &ExitRule,
    ) -> Result<Option<Arc<dyn SiteSet>>, FieldError> {
        self.host().sites(scene, exit)
    }
    fn build(&self, world: &World, recycler: Recycler) -> Result<Box<dyn Dynamics>> {
        self.host().build(world, recycler)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Model,
        name: "LatticeTetris",
        summary: "the paper's Tetris-like model on a lattice: random sequential hops down, down-diagonal or sideways, never up; exclusion (SPEC §6)",
        example: "type = \"LatticeTetris\"\nlattice = \"triangular\"   # or \"square\"\nspacing = 1.0\ndown = 1.0\ndiagonal = 0.0   # optional, square lattice only\nside = 0.5\nstay = 0.0\ntime = \"cycles\"   # or \"continuous\"",
    }
}
