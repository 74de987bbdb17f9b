//! The Tetris compaction model of Caglioti, Loreto, Herrmann and Nicodemi
//! (1997): elongated particles on a tilted square lattice, compacted by
//! tapping.

use std::sync::{Arc, OnceLock};

use discflow_core::columns::{ColumnKind, ColumnSpec, View};
use discflow_core::error::{non_negative, positive};
use discflow_core::sites::{MODEL_BITS, OCCUPIED, OPEN};
use discflow_core::{
    Clock, Direction, Dynamics, Error, Events, ExitRule, FieldError, Model, ModelInfo,
    ParticleState, PluginInfo, PluginKind, Recycler, Result, Scene, SimRng, Site, SiteSet, World,
    inventory, rng, serde_json,
};
use serde::{Deserialize, Serialize};

use super::{LatticeKind, RasterLattice};

/// The bit of a site's state that says its particle lies along the
/// up-left/down-right diagonal (clear: along up-right/down-left).
const ACROSS: u8 = 1 << 3;
const _: () = assert!(ACROSS & MODEL_BITS == ACROSS);

/// The Tetris compaction model: particles on the square lattice turned by
/// 45° (four neighbours, on the diagonals), each elongated along one of
/// the two diagonals — its orientation. Two neighbours overlap when both
/// lie along the diagonal that joins them (their long axes point at each
/// other); any other pair fits. A dense packing therefore needs
/// orientations that alternate along each diagonal, and a loose one is
/// full of defects that block each other: the geometrical frustration
/// behind the model's slow compaction (and its mapping onto an Ising-like
/// system with vacancies, orientations being spins).
///
/// Each cycle, every particle in a fresh random order tries one move: down
/// to the left or to the right (weight 1 each), or up to the left or right
/// (weight `amplitude` each while the box is tapped, 0 between taps); with
/// probability `turn` it tries to turn to the other orientation instead. A
/// move or turn happens if the excluded volume allows it. Tapping: `tap`
/// cycles with the amplitude, then `rest` cycles without, again and again
/// (model time counts cycles; a tap and its rest are one period). The
/// particles start from a loose packing: dropped one by one at random
/// columns of the top row, each with a random orientation, falling down
/// the diagonals until they stop. The density of the lower part of the box
/// ([`crate::lattice`]'s `LatticeDensity` observer, at the end of each
/// rest) then creeps up as `ρ(t) = ρ∞ − Δρ / (1 + B ln(1 + t/τ))`, the
/// inverse logarithm of Knight et al.'s experiment (1995) that Caglioti et
/// al. found in their model.
///
/// Source: E. Caglioti, V. Loreto, H. J. Herrmann, M. Nicodemi, "A
/// 'Tetris'-like model for the compaction of dry granular media", Phys.
/// Rev. Lett. 79, 1575 (1997). The rules above are our reading of the
/// model (its abstract and later descriptions of it); the paper's full text
/// was not available to us, so the move weights, the turns and the tapping
/// protocol are parameters here, not its values.
///
/// ```toml
/// [model]
/// type = "TetrisCompaction"
/// amplitude = 0.5   # weight of moves up during a tap
/// tap = 1           # cycles a tap lasts
/// rest = 20         # cycles between taps
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TetrisCompaction {
    /// The distance between neighbouring sites.
    #[serde(default = "one")]
    pub spacing: f64,
    /// Weight of each move up during a tap (moves down weigh 1).
    pub amplitude: f64,
    /// Cycles a tap lasts.
    #[serde(default = "one_cycle")]
    pub tap: u64,
    /// Cycles of rest after each tap.
    #[serde(default = "twenty")]
    pub rest: u64,
    /// Probability that an attempt is a turn rather than a move.
    #[serde(default)]
    pub turn: f64,
    #[serde(skip)]
    raster: Arc<OnceLock<Arc<RasterLattice>>>,
}

fn one() -> f64 {
    1.0
}

fn one_cycle() -> u64 {
    1
}

fn twenty() -> u64 {
    20
}

/// The orientation column.
pub const ORIENTATION: ColumnSpec = ColumnSpec {
    name: "orientation",
    summary: "the diagonal a particle lies along: 0 up-right/down-left, 1 up-left/down-right",
    kind: ColumnKind::Integer,
    views: &[] as &[View],
};

impl TetrisCompaction {
    fn raster(&self, scene: &Scene, exit: &ExitRule) -> Result<Arc<RasterLattice>, FieldError> {
        if let Some(r) = self.raster.get() {
            return Ok(r.clone());
        }
        let r = Arc::new(RasterLattice::rasterise(
            LatticeKind::Tilted,
            self.spacing,
            scene,
            exit,
        )?);
        let _ = self.raster.set(r.clone());
        Ok(r)
    }
}

#[typetag::serde]
impl Model for TetrisCompaction {
    fn validate(&self) -> Result<(), FieldError> {
        positive("spacing", self.spacing)?;
        non_negative("amplitude", self.amplitude)?;
        if !self.amplitude.is_finite() {
            return Err(FieldError::new("amplitude", "expected a finite weight"));
        }
        if self.tap == 0 {
            return Err(FieldError::new("tap", "expected at least 1 cycle"));
        }
        if !(0.0..=1.0).contains(&self.turn) {
            return Err(FieldError::new(
                "turn",
                format!("expected a probability in [0, 1], got {}", self.turn),
            ));
        }
        Ok(())
    }

    fn info(&self) -> ModelInfo {
        ModelInfo {
            time_unit: "cycle",
            steps: "cycles",
            work: "attempted moves",
            inertial: false,
            on_sites: true,
            free_hops: false,
            time_step: None,
            default_placement: "Outside",
            default_reinjection: "TopWindow",
        }
    }

    fn clock(&self) -> Clock {
        Clock::Fixed(1.0)
    }

    fn steps(&self, duration: f64) -> Result<u64, String> {
        crate::monte_carlo::whole_cycles(duration)
    }

    fn cell_size(&self, _max_diameter: f64) -> f64 {
        self.spacing / 3.0
    }

    fn columns(&self) -> Vec<ColumnSpec> {
        vec![ORIENTATION]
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
        Ok(Box::new(Compaction {
            lattice,
            amplitude: self.amplitude,
            tap: self.tap,
            rest: self.rest,
            turn: self.turn,
            order: Vec::new(),
            cycle: 0,
        }))
    }
}

/// One replica's compaction model.
struct Compaction {
    lattice: Arc<RasterLattice>,
    amplitude: f64,
    tap: u64,
    rest: u64,
    turn: f64,
    order: Vec<u32>,
    cycle: u64,
}

/// The diagonal a bond in `direction` runs along: `ACROSS` for up-left and
/// down-right, 0 for the other.
fn axis(direction: Direction) -> u8 {
    match direction {
        Direction::UpLeft | Direction::DownRight => ACROSS,
        _ => 0,
    }
}

impl Compaction {
    /// Whether a particle lying along `across` may sit on `site`, its own
    /// site `vacated` (if any) counting as empty.
    fn fits(&self, state: &[u8], site: Site, across: u8, vacated: Option<Site>) -> bool {
        let l = &self.lattice;
        let s = state[l.slot_of(site)];
        if s & OPEN == 0 || (s & OCCUPIED != 0 && Some(site) != vacated) {
            return false;
        }
        [
            Direction::UpRight,
            Direction::UpLeft,
            Direction::DownRight,
            Direction::DownLeft,
        ]
        .into_iter()
        .all(|d| {
            let Some(n) = l.step(site, d).filter(|&n| Some(n) != vacated) else {
                return true;
            };
            let ns = state[l.slot_of(n)];
            // two particles that both lie along the diagonal joining them
            // point at each other: they overlap
            ns & OCCUPIED == 0 || ns & ACROSS != axis(d) || across != axis(d)
        })
    }

    /// Drops the waiting particles in, one by one: a random column of the
    /// top row, a random orientation, then down the diagonals while it can.
    fn deposit(&self, world: &mut World, rng: &mut SimRng) -> Result<()> {
        let l = self.lattice.clone();
        let top: Vec<Site> = (0..l.rows())
            .rev()
            .find_map(|row| {
                let line: Vec<Site> = l
                    .columns(row)
                    .map(|c| Site::new(row, c))
                    .filter(|&s| l.flag_slice()[l.slot_of(s)] & OPEN != 0)
                    .collect();
                (!line.is_empty()).then_some(line)
            })
            .unwrap_or_default();
        let waiting: Vec<usize> = (0..world.len())
            .filter(|&i| world.particles().state[i] == ParticleState::Waiting)
            .collect();
        for (placed, i) in waiting.into_iter().enumerate() {
            let across = if rng::bits(rng) >> 63 == 1 { ACROSS } else { 0 };
            let Some((particles, sites)) = world.lattice_mut() else {
                return Err(not_on_sites());
            };
            // a free spot on the top row, tried a few times
            let mut at = None;
            for _ in 0..100 {
                let s = top[rng::below(rng, top.len() as u32) as usize];
                if self.fits(&sites.state, s, across, None) {
                    at = Some(s);
                    break;
                }
            }
            let Some(mut s) = at else {
                return Err(Error::Field(FieldError::new(
                    "particles",
                    format!(
                        "the box holds only {placed} particles dropped in loosely; lower the count"
                    ),
                )));
            };
            loop {
                let ways: Vec<Site> = [Direction::DownLeft, Direction::DownRight]
                    .into_iter()
                    .filter_map(|d| l.step(s, d))
                    .filter(|&n| self.fits(&sites.state, n, across, None))
                    .collect();
                if ways.is_empty() {
                    break;
                }
                s = ways[rng::below(rng, ways.len() as u32) as usize];
            }
            sites.state[l.slot_of(s)] |= OCCUPIED | across;
            sites.site[i] = s;
            particles.position[i] = l.centre_of(s);
            particles.state[i] = ParticleState::Active;
            particles
                .columns
                .int_mut(ORIENTATION.name)
                .map_err(column_error)?[i] = i64::from(across != 0);
        }
        Ok(())
    }

    /// One attempt of particle `i`.
    fn attempt(&self, i: usize, shaken: bool, world: &mut World, rng: &mut SimRng) {
        let l = &*self.lattice;
        let Some((particles, sites)) = world.lattice_mut() else {
            return;
        };
        let from = sites.site[i];
        let slot = l.slot_of(from);
        let across = sites.state[slot] & ACROSS;
        if self.turn > 0.0 && rng::uniform(rng) < self.turn {
            let turned = across ^ ACROSS;
            if self.fits(&sites.state, from, turned, Some(from)) {
                sites.state[slot] ^= ACROSS;
                if let Ok(o) = particles.columns.int_mut(ORIENTATION.name) {
                    o[i] = i64::from(turned != 0);
                }
            }
            return;
        }
        let up = if shaken { self.amplitude } else { 0.0 };
        let u = rng::uniform(rng) * (2.0 + 2.0 * up);
        let direction = if u < 1.0 {
            Direction::DownLeft
        } else if u < 2.0 {
            Direction::DownRight
        } else if u < 2.0 + up {
            Direction::UpLeft
        } else {
            Direction::UpRight
        };
        let Some(to) = l.step(from, direction) else {
            return;
        };
        if !self.fits(&sites.state, to, across, Some(from)) {
            return;
        }
        sites.state[slot] &= !(OCCUPIED | ACROSS);
        sites.state[l.slot_of(to)] |= OCCUPIED | across;
        sites.site[i] = to;
        particles.position[i] = l.centre_of(to);
    }
}

fn not_on_sites() -> Error {
    Error::Run {
        step: 0,
        message: "the Tetris compaction model runs on a world on sites".to_string(),
    }
}

fn column_error(e: discflow_core::columns::MissingColumn) -> Error {
    Error::Run {
        step: 0,
        message: format!("Tetris compaction: {e}"),
    }
}

impl Dynamics for Compaction {
    fn setup(&mut self, world: &mut World, rng: &mut SimRng) -> Result<()> {
        let same = world
            .sites()
            .is_some_and(|s| std::ptr::addr_eq(Arc::as_ptr(s.set()), Arc::as_ptr(&self.lattice)));
        if !same {
            return Err(not_on_sites());
        }
        // the orientations, in the sites' bits (a checkpoint restores the
        // column; a fresh run has none yet and drops the particles in)
        let orient: Vec<i64> = world
            .particles()
            .columns
            .int(ORIENTATION.name)
            .map_err(column_error)?
            .to_vec();
        if let Some((particles, sites)) = world.lattice_mut() {
            for s in &mut sites.state {
                *s &= !ACROSS;
            }
            for i in 0..particles.len() {
                let site = sites.site[i];
                if site != Site::NONE && orient[i] != 0 {
                    sites.state[self.lattice.slot_of(site)] |= ACROSS;
                }
            }
        }
        self.deposit(world, rng)?;
        self.order = (0..world.len() as u32).collect();
        Ok(())
    }

    fn hard_core(&self) -> bool {
        true
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        discflow_core::checkpoint::save_state(&(&self.order, self.cycle))
    }

    fn restore_state(&mut self, world: &World, state: serde_json::Value) -> Result<()> {
        let (order, cycle): (Vec<u32>, u64) =
            discflow_core::checkpoint::load_state("Tetris compaction", state)?;
        if order.len() != world.len() {
            return Err(discflow_core::checkpoint::mismatch(
                "the saved Tetris compaction state is not for this many particles",
            ));
        }
        self.order = order;
        self.cycle = cycle;
        Ok(())
    }

    fn step(&mut self, world: &mut World, rng: &mut SimRng, _events: &mut Events) -> Result<f64> {
        let shaken = self.cycle % (self.tap + self.rest) < self.tap;
        self.cycle += 1;
        rng::shuffle_fast(rng, &mut self.order);
        for k in 0..self.order.len() {
            let i = self.order[k] as usize;
            if world.particles().state[i] == ParticleState::Active {
                self.attempt(i, shaken, world, rng);
            }
        }
        Ok(1.0)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Model,
        name: "TetrisCompaction",
        summary: "the Tetris compaction model (Caglioti et al. 1997): elongated particles on a tilted square lattice, tapped",
        example: "type = \"TetrisCompaction\"\namplitude = 0.5   # weight of moves up during a tap\ntap = 1\nrest = 20\nturn = 0.0   # optional: probability an attempt is a turn\nspacing = 1.0",
    }
}
