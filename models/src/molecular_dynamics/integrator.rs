//! The velocity-Verlet integrator (SPEC §3), generic over the contact law.

use discflow_core::serde_json;
use discflow_core::{
    ContactLaw, DVec2, Dynamics, Error, Events, ParticleState, Recycler, Result, SimRng, World,
};
use serde::{Deserialize, Serialize};

use super::MolecularDynamics;
use super::awake::with_pool_awake;
use super::drift::{DriftContext, Stale, fastest, kick, kick_and_drift};
use super::forces::{Fixed, ForceScratch, accelerations};
use super::spin::{NoSpin, Spin};
use crate::neighbor_list::NeighborList;

/// More particles than this to move the reference of, in one step, and
/// the list is built instead.
const MOVED_MAX: usize = 16;

/// One replica's MD state, generic over the contact law so that the
/// built-in law is inlined into the force loop, and over what turns the
/// discs ([`NoSpin`] for frictionless discs, [`super::Rotation`] under a
/// friction law).
pub struct MdDynamics<C: ?Sized + ContactLaw, S: Spin = NoSpin> {
    contact: Box<C>,
    spin: S,
    dt: f64,
    recycler: Recycler,
    accel: Vec<DVec2>,
    fixed: Fixed,
    neighbors: NeighborList,
    step: u64,
    min_radius: f64,
    scratch: ForceScratch,
    leaving: Vec<u32>,
    /// The particles whose references went stale this step.
    moved: Vec<u32>,
    /// From this many particles the steps split over the threads
    /// ([`MolecularDynamics::parallel_from`]).
    parallel_from: usize,
}

impl<C: ?Sized + ContactLaw> MdDynamics<C> {
    /// The integrator for one replica of `model`, with the contact law
    /// `contact`, for discs that do not turn.
    pub fn new(contact: Box<C>, model: &MolecularDynamics, recycler: Recycler) -> Self {
        Self::turning(contact, NoSpin, model, recycler)
    }
}

impl<C: ?Sized + ContactLaw, S: Spin> MdDynamics<C, S> {
    /// The integrator for one replica of `model`, with the contact law
    /// `contact`, whose discs turn as `spin` says.
    pub fn turning(
        contact: Box<C>,
        spin: S,
        model: &MolecularDynamics,
        recycler: Recycler,
    ) -> Self {
        Self {
            contact,
            spin,
            dt: model.dt,
            recycler,
            accel: Vec::new(),
            fixed: Fixed {
                gravity: model.gravity,
                ..Fixed::default()
            },
            neighbors: NeighborList::new(model.skin),
            step: 0,
            min_radius: f64::INFINITY,
            scratch: ForceScratch::default(),
            leaving: Vec::new(),
            moved: Vec::new(),
            parallel_from: model.parallel_from,
        }
    }

    /// The Verlet list (for tests and diagnostics).
    pub fn neighbors(&self) -> &NeighborList {
        &self.neighbors
    }

    /// What turns the discs (for tests and diagnostics).
    pub fn spin(&self) -> &S {
        &self.spin
    }

    /// Whether this step runs split over the threads of the current pool:
    /// a large replica (`accel` holds one entry a particle once set up) in
    /// a pool of more than one thread.
    fn split(&self) -> bool {
        self.accel.len() >= self.parallel_from && rayon::current_num_threads() > 1
    }

    /// Accelerations of every particle from the current positions and
    /// velocities ([`Spin::accelerations`]), `dt` after the last ones.
    fn compute_accelerations(&mut self, world: &World, dt: f64) {
        let split = self.split();
        self.spin.accelerations(
            &*self.contact,
            &self.neighbors,
            world,
            &self.fixed,
            &mut self.accel,
            &mut self.scratch,
            split,
            dt,
        );
    }

    /// The first half kick and the drift. Notes who crossed the exit (in
    /// `leaving`, ascending) and returns who moved more than half the skin
    /// from their reference positions; fails when one moves more than half
    /// the smallest radius in a step.
    fn kick_and_drift(&mut self, world: &mut World) -> Result<Stale> {
        let split = self.split();
        let scene = world.scene_arc().clone();
        let periodic = world.grid().layout().periodicity().cloned();
        let p = world.particles_mut();
        let context = DriftContext {
            dt: self.dt,
            accel: &self.accel,
            state: &p.state,
            reference: self.neighbors.reference(),
            half_skin2: 0.25 * self.neighbors.skin() * self.neighbors.skin(),
            scene: &scene,
            periodic,
            recycler: &self.recycler,
        };
        let (x, v) = (&mut p.position, &mut p.velocity);
        let drift = kick_and_drift(&context, x, v, &mut self.leaving, split);
        let limit = 0.5 * self.min_radius / self.dt;
        if drift.suspect(limit) {
            let (s2, i) = fastest(&p.velocity, &p.state);
            let speed = s2.sqrt();
            if speed.is_nan() || speed > limit || !p.position[i].is_finite() {
                return Err(self.blow_up(world, i, speed));
            }
        }
        Ok(drift.stale)
    }

    fn blow_up(&self, world: &World, i: usize, speed: f64) -> Error {
        let p = world.particles();
        let hint = self
            .contact
            .contact_time(p.mass[i], p.diameter[i])
            .map(|t| {
                format!(
                    "; a contact lasts about {t:.3} time units, so dt should be below {:.3}",
                    t / 20.0
                )
            })
            .unwrap_or_default();
        Error::Run {
            step: self.step,
            message: format!(
                "the simulation blew up: particle {i} at ({:.4}, {:.4}) moves {speed:.3e} per unit time, \
                 more than half its radius per step; dt = {} is too large{hint}",
                p.position[i].x, p.position[i].y, self.dt
            ),
        }
    }
}

impl<C: ?Sized + ContactLaw, S: Spin> Dynamics for MdDynamics<C, S> {
    fn setup(&mut self, world: &mut World, _rng: &mut SimRng) -> Result<()> {
        let n = world.len();
        self.accel = vec![DVec2::ZERO; n];
        self.fixed = Fixed::of(world, self.fixed.gravity);
        self.min_radius = world
            .particles()
            .radius
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        self.recycler.setup(world)?;
        self.neighbors.build(world, self.split());
        self.spin.setup(world);
        self.compute_accelerations(world, 0.0);
        Ok(())
    }

    fn heap_bytes(&self) -> usize {
        self.accel.capacity() * 16
            + self.fixed.inv_mass.capacity() * 8
            + self.neighbors.heap_bytes()
            + self.scratch.heap_bytes()
            + self.recycler.heap_bytes()
            + self.spin.heap_bytes()
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        let state = MdState {
            accel: self.accel.clone(),
            neighbors: self.neighbors.clone(),
            waiting: self.recycler.save_waiting(),
            step: self.step,
            spin: self.spin.save()?,
        };
        discflow_core::checkpoint::save_state(&state)
    }

    fn restore_state(&mut self, world: &World, state: serde_json::Value) -> Result<()> {
        let s: MdState = discflow_core::checkpoint::load_state("molecular dynamics", state)?;
        let n = world.len();
        if s.accel.len() != n || !s.neighbors.fits(n) {
            return Err(discflow_core::checkpoint::mismatch(format!(
                "the saved molecular-dynamics state is not for {n} particles"
            )));
        }
        self.accel = s.accel;
        // the list as it was, so that it is rebuilt on the same steps as in
        // a run never interrupted (its contents change no bit of a force)
        self.neighbors = s.neighbors;
        self.neighbors.restored(world);
        self.recycler.restore_waiting(s.waiting, n)?;
        self.spin.restore(s.spin, n)?;
        self.step = s.step;
        Ok(())
    }

    /// A step split over the threads keeps the pool's other threads awake
    /// from its start to its end ([`with_pool_awake`]).
    fn step(&mut self, world: &mut World, rng: &mut SimRng, events: &mut Events) -> Result<f64> {
        if self.split() {
            with_pool_awake(|| self.step_here(world, rng, events))?;
        } else {
            self.step_here(world, rng, events)?;
        }
        Ok(self.dt)
    }
}

impl<C: ?Sized + ContactLaw, S: Spin> MdDynamics<C, S> {
    /// One step of velocity Verlet.
    ///
    /// Between builds the world's grid holds each disc where the list last
    /// saw it (the drift does not move it there); a reinjection's room
    /// check reads the grid, so it is brought up to date before any disc
    /// comes back in (a step in a few hundred, in the paper's hopper), and
    /// no result depends on the skin or the list's schedule.
    fn step_here(
        &mut self,
        world: &mut World,
        rng: &mut SimRng,
        events: &mut Events,
    ) -> Result<()> {
        self.step += 1;
        // who came back in (their references are stale), and whether one
        // went out to wait (the list must lose it)
        let (moved, mut rebuild) = (&mut self.moved, false);
        moved.clear();
        if self.recycler.has_waiting() {
            world.rebuild_grid();
        }
        self.recycler
            .retry_waiting(world, rng, events, |i| moved.push(i as u32));

        self.spin.kick_and_turn(world, self.dt);
        let stale = self.kick_and_drift(world)?;

        // exits and reinjection, in index order
        if !self.leaving.is_empty() {
            world.rebuild_grid();
        }
        for k in 0..self.leaving.len() {
            let i = self.leaving[k];
            self.spin.left(world, i as usize);
            if self.recycler.recycle(i as usize, world, rng, events) {
                self.moved.push(i);
            } else {
                rebuild = true;
            }
        }

        // a few particles that moved half a skin, or came back in (discs in
        // flight above a pile, most often), move their references and add
        // their new pairs instead of the list being built
        match stale.few() {
            Some(few) => self.moved.extend_from_slice(few),
            None => rebuild = true,
        }
        if rebuild
            || self.moved.len() > MOVED_MAX
            || !(self.moved.is_empty() || self.neighbors.update(world, &self.moved))
        {
            self.neighbors.build(world, self.split());
        }
        self.compute_accelerations(world, self.dt);
        let p = world.particles_mut();
        kick(
            &mut p.velocity,
            &self.accel,
            &p.state,
            self.dt,
            self.split(),
        );
        self.spin.kick(world, self.dt);
        Ok(())
    }
}

/// Accelerations from a brute-force loop over every pair and every boundary
/// piece, independent of the Verlet list and the cell lists (for tests).
pub fn brute_force_accelerations(
    world: &World,
    contact: &dyn ContactLaw,
    gravity: f64,
) -> Vec<DVec2> {
    let p = world.particles();
    let n = p.len();
    let mut acc = vec![DVec2::ZERO; n];
    let active = |i: usize| p.state[i] == ParticleState::Active;
    for i in (0..n).filter(|&i| active(i)) {
        for j in (i + 1..n).filter(|&j| active(j)) {
            let d = world.grid().image(p.position[i] - p.position[j]);
            let reach = p.radius[i] + p.radius[j];
            let dist = d.length();
            if dist < reach && dist > 0.0 {
                let normal = d / dist;
                let vn = (p.velocity[i] - p.velocity[j]).dot(normal);
                let f = normal * contact.normal_force(reach - dist, reach, vn, 1.0);
                acc[i] += f;
                acc[j] -= f;
            }
        }
        let (xi, ri, vi) = (p.position[i], p.radius[i], p.velocity[i]);
        world.scene().contacts_brute(xi, ri, |s, damping| {
            let vn = 2.0 * vi.dot(s.normal);
            acc[i] +=
                s.normal * contact.normal_force(2.0 * (ri - s.distance), 2.0 * ri, vn, damping);
        });
    }
    for i in (0..n).filter(|&i| active(i)) {
        acc[i] = acc[i] / p.mass[i] - DVec2::new(0.0, gravity);
    }
    acc
}

impl<C: ?Sized + ContactLaw, S: Spin> MdDynamics<C, S> {
    /// The accelerations the integrator uses now.
    pub fn accelerations(&self) -> &[DVec2] {
        &self.accel
    }

    /// Accelerations from the world's current state through the
    /// integrator's own Verlet list as it stands, not built again, with
    /// the frictionless force pass (for tests: the list must hold every
    /// touching pair at every step).
    pub fn accelerations_from_its_list(&self, world: &World) -> Vec<DVec2> {
        let mut acc = vec![DVec2::ZERO; world.len()];
        let mut scratch = ForceScratch::default();
        accelerations(
            &*self.contact,
            &self.neighbors,
            world,
            &self.fixed,
            &mut acc,
            &mut scratch,
            false,
        );
        acc
    }
}

/// Accelerations as the integrator computes them — Verlet list, cell lists
/// for the walls — from the world's current state (for tests).
pub fn list_accelerations(world: &mut World, model: &MolecularDynamics) -> Vec<DVec2> {
    let mut md =
        MdDynamics::<dyn ContactLaw>::new(model.contact.clone(), model, Recycler::closed());
    md.accel = vec![DVec2::ZERO; world.len()];
    md.fixed = Fixed::of(world, model.gravity);
    md.neighbors.build(world, false);
    md.compute_accelerations(world, 0.0);
    md.accel
}

/// What a checkpoint keeps of [`MdDynamics`]: the accelerations of the last
/// half kick and the Verlet list with its reference positions.
#[derive(Serialize, Deserialize)]
struct MdState {
    accel: Vec<DVec2>,
    neighbors: NeighborList,
    waiting: Vec<u32>,
    step: u64,
    /// The rotational state of discs that turn (absent for those that do not).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    spin: Option<serde_json::Value>,
}
