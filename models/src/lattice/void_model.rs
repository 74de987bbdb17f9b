//! The void model of granular drainage (Mullins 1972; Caram & Hong 1991):
//! particles on a full lattice, voids entering at the orifice and climbing.

use std::sync::{Arc, OnceLock};

use discflow_core::columns::ColumnSpec;
use discflow_core::error::positive;
use discflow_core::sites::{EXIT, OCCUPIED, OPEN};
use discflow_core::{
    Clock, Direction, Dynamics, Error, Events, ExitRule, FieldError, Model, ModelInfo, PluginInfo,
    PluginKind, Recycler, Result, Scene, SimRng, Site, SiteSet, World, inventory, rng, serde_json,
};
use serde::{Deserialize, Serialize};

use super::{LatticeKind, RasterLattice};

/// The void model: the container is filled with particles on a lattice
/// (triangular by default); particles leave only through the orifice, and
/// each that leaves leaves a void behind, which climbs. Every step:
///
/// 1. each void, in a fresh random order, moves up one row: to its
///    upper-left or upper-right neighbour with probability 1/2 each (the
///    other if one is closed), swapping with the particle there, which
///    moves down into the void's site; when the site it chose holds no
///    particle (another void), it waits. A void whose way up is closed on
///    both sides — under an obstacle, or on the top row — stays an empty
///    site, followed no further (the reinjection fills the top row). The
///    model is meant for a full container (as many particles as open
///    sites, or more): below the free surface of one partly filled, voids
///    wait;
/// 2. each particle on a site right above an exit (the orifice) leaves
///    with probability `release`, leaving a void there; it comes back by
///    the scenario's reinjection (by default on the top row, within
///    `|x| <= L/4`), so a full container stays full.
///
/// For a point orifice and dilute voids, the mean downward flux of
/// particles at height `z` above it is Gaussian in `x` with variance
/// `2 b z`, `b = a / (4 √3)` on the triangular lattice of spacing `a`
/// (each row of height `√3 a / 2` a step of `±a/2`): the kinematic model
/// of Nedderman and Tüzün (1979). Sources: W. W. Mullins, J. Appl. Phys.
/// 43, 665 (1972); H. Caram and D. C. Hong, Phys. Rev. Lett. 67, 828
/// (1991).
///
/// ```toml
/// [model]
/// type = "VoidModel"
/// lattice = "triangular"   # or "square" (voids climb to the up-diagonals)
/// release = 0.2            # per step and orifice site
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VoidModel {
    /// Square or triangular.
    #[serde(default)]
    pub lattice: LatticeKind,
    /// The distance between neighbouring sites.
    #[serde(default = "one")]
    pub spacing: f64,
    /// Probability per step that a particle on a site above an exit leaves.
    #[serde(default = "one")]
    pub release: f64,
    #[serde(skip)]
    raster: Arc<OnceLock<Arc<RasterLattice>>>,
}

fn one() -> f64 {
    1.0
}

impl VoidModel {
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
        if r.exit_sites() == 0 {
            return Err(FieldError::new(
                "spacing",
                format!(
                    "the void model drains through an orifice, but no site of the {} lattice of spacing {} leads out: the exit is closed or narrower than one site",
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
impl Model for VoidModel {
    fn validate(&self) -> Result<(), FieldError> {
        positive("spacing", self.spacing)?;
        if !self.spacing.is_finite() {
            return Err(FieldError::new("spacing", "expected a finite spacing"));
        }
        if !(self.release > 0.0 && self.release <= 1.0) {
            return Err(FieldError::new(
                "release",
                format!("expected a probability in (0, 1], got {}", self.release),
            ));
        }
        Ok(())
    }

    fn info(&self) -> ModelInfo {
        ModelInfo {
            time_unit: "step",
            steps: "steps",
            work: "void moves",
            inertial: false,
            on_sites: true,
            free_hops: true,
            time_step: None,
            default_placement: "FillSites",
            default_reinjection: "TopWindow",
        }
    }

    fn clock(&self) -> Clock {
        Clock::Fixed(1.0)
    }

    fn steps(&self, duration: f64) -> Result<u64, String> {
        crate::monte_carlo::whole_cycles(duration).map_err(|_| {
            format!("the void model counts steps: expected a whole number >= 0, got {duration}")
        })
    }

    fn cell_size(&self, _max_diameter: f64) -> f64 {
        self.spacing / 3.0
    }

    fn columns(&self) -> Vec<ColumnSpec> {
        Vec::new()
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
        Ok(Box::new(VoidDynamics {
            lattice,
            recycler,
            release: self.release,
            voids: Vec::new(),
            kept: Vec::new(),
            returned: Vec::new(),
            followed: Vec::new(),
            orifice: Vec::new(),
            occupant: Vec::new(),
        }))
    }
}

/// One replica's void model.
struct VoidDynamics {
    lattice: Arc<RasterLattice>,
    recycler: Recycler,
    release: f64,
    /// The voids being followed, in the order they came.
    voids: Vec<Site>,
    /// The voids after this step's climbs (kept between steps for its
    /// allocation).
    kept: Vec<Site>,
    /// The particles that came back at this step's start.
    returned: Vec<u32>,
    /// One bit a slot: a void already in `kept`. A stale entry (a void
    /// filled by a particle coming back, then emptied by a climb into it)
    /// would otherwise be followed twice. All clear between steps.
    followed: Vec<u64>,
    /// The open sites right above an exit.
    orifice: Vec<Site>,
    /// Which particle is on each slot (`u32::MAX`: none), for swaps.
    occupant: Vec<u32>,
}

impl VoidDynamics {
    /// The particle on `site`, if any.
    fn on(&self, site: Site) -> Option<usize> {
        let p = self.occupant[self.lattice.slot_of(site)];
        (p != u32::MAX).then_some(p as usize)
    }

    /// Each slot's particle, from the world.
    fn index(&mut self, world: &World) {
        self.occupant.clear();
        self.occupant.resize(self.lattice.slots(), u32::MAX);
        self.followed.clear();
        self.followed.resize(self.lattice.slots().div_ceil(64), 0);
        if let Some(sites) = world.sites() {
            for (i, &s) in sites.site.iter().enumerate() {
                if s != Site::NONE {
                    self.occupant[self.lattice.slot_of(s)] = i as u32;
                }
            }
        }
    }

    /// Particle `i` moves from its site `from` down into the void `to`.
    fn drop_into(&mut self, i: usize, from: Site, to: Site, world: &mut World) {
        let l = &self.lattice;
        let Some((particles, sites)) = world.lattice_mut() else {
            return;
        };
        sites.state[l.slot_of(from)] &= !OCCUPIED;
        sites.state[l.slot_of(to)] |= OCCUPIED;
        sites.site[i] = to;
        particles.position[i] = l.centre_of(to);
        self.occupant[l.slot_of(from)] = u32::MAX;
        self.occupant[l.slot_of(to)] = i as u32;
    }

    fn is_followed(&self, site: Site) -> bool {
        let slot = self.lattice.slot_of(site);
        self.followed[slot / 64] >> (slot % 64) & 1 != 0
    }

    fn follow(&mut self, site: Site) {
        let slot = self.lattice.slot_of(site);
        self.followed[slot / 64] |= 1 << (slot % 64);
    }

    /// Whether `site` is open (a particle may be there).
    fn open(&self, site: Site) -> bool {
        self.lattice.flag_slice()[self.lattice.slot_of(site)] & OPEN != 0
    }

    /// One void's climb: its site after the step (up one row, or where it
    /// was when the site it chose is empty), or `None` when both ways up
    /// are closed.
    fn climb(&mut self, void: Site, world: &mut World, rng: &mut SimRng) -> Option<Site> {
        let left = self
            .lattice
            .step(void, Direction::UpLeft)
            .filter(|&s| self.open(s));
        let right = self
            .lattice
            .step(void, Direction::UpRight)
            .filter(|&s| self.open(s));
        let up = match (left, right) {
            // one random bit picks the side, without a branch to mispredict
            (Some(l), Some(r)) => [l, r][(rng::bits(rng) >> 63) as usize],
            (Some(s), None) | (None, Some(s)) => s,
            (None, None) => return None,
        };
        let Some(i) = self.on(up) else {
            // another void, or the free surface: wait
            return Some(void);
        };
        self.drop_into(i, up, void, world);
        Some(up)
    }

    /// A particle on an orifice site leaves: it is reported, comes back (or
    /// waits) by the recycler, and leaves a void.
    fn release_from(
        &mut self,
        site: Site,
        world: &mut World,
        rng: &mut SimRng,
        events: &mut Events,
    ) {
        let Some(i) = self.on(site) else { return };
        let exit = [Direction::DownLeft, Direction::DownRight, Direction::Down]
            .into_iter()
            .filter_map(|d| self.lattice.step(site, d))
            .find(|&s| self.lattice.flag_slice()[self.lattice.slot_of(s)] & EXIT != 0);
        let Some(exit) = exit else { return };
        let centre = self.lattice.centre_of(exit);
        if let Some((particles, sites)) = world.lattice_mut() {
            sites.vacate(i);
            particles.position[i] = centre;
        }
        self.occupant[self.lattice.slot_of(site)] = u32::MAX;
        if self.recycler.recycle(i, world, rng, events) {
            let back = world.sites().map(|s| s.site[i]).unwrap_or(Site::NONE);
            if back != Site::NONE {
                self.occupant[self.lattice.slot_of(back)] = i as u32;
            }
        }
        self.voids.push(site);
    }
}

impl Dynamics for VoidDynamics {
    fn setup(&mut self, world: &mut World, _rng: &mut SimRng) -> Result<()> {
        let same = world
            .sites()
            .is_some_and(|s| std::ptr::addr_eq(Arc::as_ptr(s.set()), Arc::as_ptr(&self.lattice)));
        if !same {
            return Err(Error::Run {
                step: 0,
                message: "the void model runs on the world of its own lattice".to_string(),
            });
        }
        self.recycler.setup(world)?;
        let l = &self.lattice;
        self.orifice = l
            .sites_with_flags()
            .filter(|&(s, f)| {
                f & (OPEN | EXIT) == OPEN
                    && [Direction::DownLeft, Direction::DownRight, Direction::Down]
                        .into_iter()
                        .filter_map(|d| l.step(s, d))
                        .any(|n| l.flag_slice()[l.slot_of(n)] & EXIT != 0)
            })
            .map(|(s, _)| s)
            .collect();
        self.index(world);
        Ok(())
    }

    /// After a perturbation: which particle is on which slot, again, and
    /// every void that can climb followed, in slot order — an open site
    /// (not an exit) left empty under an occupied one, wherever the
    /// perturbation left it. (The voids followed before may have been
    /// filled, and the sites the shaken particles left are new voids.)
    fn world_changed(&mut self, world: &World) -> Result<()> {
        self.index(world);
        let l = &self.lattice;
        let voids = l
            .sites_with_flags()
            .filter(|&(s, f)| {
                f & (OPEN | EXIT) == OPEN
                    && self.on(s).is_none()
                    && [Direction::UpLeft, Direction::UpRight]
                        .into_iter()
                        .filter_map(|d| l.step(s, d))
                        .any(|up| self.on(up).is_some())
            })
            .map(|(s, _)| s)
            .collect();
        self.voids = voids;
        Ok(())
    }

    fn hard_core(&self) -> bool {
        true
    }

    fn heap_bytes(&self) -> usize {
        self.occupant.capacity() * 4
            + (self.voids.capacity() + self.kept.capacity() + self.followed.capacity()) * 8
            + self.recycler.heap_bytes()
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        discflow_core::checkpoint::save_state(&(
            &self.voids.iter().map(|s| s.0).collect::<Vec<_>>(),
            self.recycler.save_waiting(),
        ))
    }

    fn restore_state(&mut self, world: &World, state: serde_json::Value) -> Result<()> {
        let (voids, waiting): (Vec<u64>, Vec<u32>) =
            discflow_core::checkpoint::load_state("void model", state)?;
        if voids
            .iter()
            .any(|&v| self.lattice.try_slot(Site(v)).is_none())
        {
            return Err(discflow_core::checkpoint::mismatch(
                "the saved voids are not on this lattice",
            ));
        }
        self.recycler.restore_waiting(waiting, world.len())?;
        self.voids = voids.into_iter().map(Site).collect();
        self.index(world);
        Ok(())
    }

    fn step(&mut self, world: &mut World, rng: &mut SimRng, events: &mut Events) -> Result<f64> {
        // particles waiting outside come back first
        if self.recycler.has_waiting() {
            let mut back = std::mem::take(&mut self.returned);
            back.clear();
            self.recycler
                .retry_waiting(world, rng, events, |i| back.push(i as u32));
            if let Some(sites) = world.sites() {
                for &i in &back {
                    let s = sites.site[i as usize];
                    if s != Site::NONE {
                        self.occupant[self.lattice.slot_of(s)] = i;
                    }
                }
            }
            self.returned = back;
        }
        rng::shuffle_fast(rng, &mut self.voids);
        let mut kept = std::mem::take(&mut self.kept);
        kept.clear();
        for k in 0..self.voids.len() {
            let v = self.voids[k];
            // a void filled since (a particle came back onto it) is gone,
            // and two that met are one
            if self.on(v).is_some() || self.is_followed(v) {
                continue;
            }
            if let Some(up) = self.climb(v, world, rng) {
                self.follow(up);
                kept.push(up);
            }
        }
        for &v in &kept {
            let slot = self.lattice.slot_of(v);
            self.followed[slot / 64] = 0;
        }
        self.kept = std::mem::replace(&mut self.voids, kept);
        for k in 0..self.orifice.len() {
            let site = self.orifice[k];
            if self.on(site).is_some() && (self.release >= 1.0 || rng::uniform(rng) < self.release)
            {
                self.release_from(site, world, rng, events);
            }
        }
        Ok(1.0)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Model,
        name: "VoidModel",
        summary: "the void model (Mullins; Caram & Hong): a full lattice drains through the orifice, voids climb to the upper-left or upper-right neighbour",
        example: "type = \"VoidModel\"\nlattice = \"triangular\"   # or \"square\"\nspacing = 1.0\nrelease = 1.0   # probability per step that a particle above an exit leaves",
    }
}
