//! The velocity-Verlet integrator (SPEC §3), generic over the contact law.

use discflow_core::serde_json;
use discflow_core::{
    ContactLaw, DVec2, Dynamics, Error, Events, ParticleState, Recycler, Result, SimRng, World,
};
use serde::{Deserialize, Serialize};

use super::MolecularDynamics;
use super::pair_forces::{Touching, add_pair_forces};
use crate::neighbor_list::NeighborList;

/// One replica's MD state, generic over the contact law so that the
/// built-in law is inlined into the force loop.
pub struct MdDynamics<C: ?Sized + ContactLaw> {
    contact: Box<C>,
    dt: f64,
    gravity: f64,
    recycler: Recycler,
    accel: Vec<DVec2>,
    inv_mass: Vec<f64>,
    neighbors: NeighborList,
    step: u64,
    min_radius: f64,
    touching: Vec<Touching>,
    leaving: Vec<u32>,
}

impl<C: ?Sized + ContactLaw> MdDynamics<C> {
    /// The integrator for one replica of `model`, with the contact law `contact`.
    pub fn new(contact: Box<C>, model: &MolecularDynamics, recycler: Recycler) -> Self {
        Self {
            contact,
            dt: model.dt,
            gravity: model.gravity,
            recycler,
            accel: Vec::new(),
            inv_mass: Vec::new(),
            neighbors: NeighborList::new(model.skin),
            step: 0,
            min_radius: f64::INFINITY,
            touching: Vec::new(),
            leaving: Vec::new(),
        }
    }

    /// The Verlet list (for tests and diagnostics).
    pub fn neighbors(&self) -> &NeighborList {
        &self.neighbors
    }

    /// Accelerations of every particle from the current positions and
    /// velocities: pair forces from the Verlet list, then the boundary
    /// contacts of the particles the list found near one, then `F/m − g`.
    fn compute_accelerations(&mut self, world: &World) {
        let p = world.particles();
        let acc = &mut self.accel;
        acc.iter_mut().for_each(|a| *a = DVec2::ZERO);
        let (x, v, r) = (&p.position, &p.velocity, &p.radius);
        add_pair_forces(
            &*self.contact,
            &self.neighbors,
            (x, v, r),
            world.grid().layout().periodicity(),
            acc,
            &mut self.touching,
        );
        let scene = world.scene();
        let contact = &self.contact;
        self.neighbors.for_each_near_wall(|i, pieces| {
            let (xi, ri) = (x[i], r[i]);
            let mut fi = acc[i];
            scene.contacts_among_ids(pieces, xi, ri, |s, damping| {
                // the mirror image: overlap 2 delta, approach speed 2 v·n
                let delta = ri - s.distance;
                let vn = 2.0 * v[i].dot(s.normal);
                let f = contact.normal_force(2.0 * delta, 2.0 * ri, vn, damping);
                fi += s.normal * f;
            });
            acc[i] = fi;
        });
        let g = DVec2::new(0.0, self.gravity);
        for ((a, m), s) in acc.iter_mut().zip(&self.inv_mass).zip(&p.state) {
            if *s == ParticleState::Active {
                *a = *a * *m - g;
            }
        }
    }

    /// The first half kick and the drift. Notes who crossed the exit (in
    /// `leaving`, ascending) and returns whether some particle moved more
    /// than half the skin since the list was built; fails when one moves
    /// more than half the smallest radius in a step.
    fn kick_and_drift(&mut self, world: &mut World) -> Result<bool> {
        let dt = self.dt;
        let limit = 0.5 * self.min_radius / dt;
        let mut fastest = (0.0f64, 0usize);
        let scene = world.scene_arc().clone();
        let periodic = world.grid().layout().periodicity().cloned();
        let image = |d: DVec2| periodic.as_ref().map_or(d, |p| p.image(d));
        let reference = self.neighbors.reference();
        let half_skin2 = 0.25 * self.neighbors.skin() * self.neighbors.skin();
        let mut stale = reference.len() != world.len();
        self.leaving.clear();
        let p = world.particles_mut();
        let particles = p.position.iter_mut().zip(&mut p.velocity).zip(&p.state);
        for (i, ((x, v), state)) in particles.enumerate() {
            if *state != ParticleState::Active {
                continue;
            }
            *v += self.accel[i] * (0.5 * dt);
            *x = scene.wrap(*x + *v * dt);
            let s2 = v.length_squared();
            if s2.is_nan() || s2 > fastest.0 {
                fastest = (s2, i);
            }
            if self.recycler.has_left(*x) {
                self.leaving.push(i as u32);
            }
            if !stale && image(*x - reference[i]).length_squared() > half_skin2 {
                stale = true;
            }
        }
        let speed = fastest.0.sqrt();
        if speed.is_nan() || speed > limit || !world.particles().position[fastest.1].is_finite() {
            return Err(self.blow_up(world, fastest.1, speed));
        }
        Ok(stale)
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

impl<C: ?Sized + ContactLaw> Dynamics for MdDynamics<C> {
    fn setup(&mut self, world: &mut World, _rng: &mut SimRng) -> Result<()> {
        let n = world.len();
        self.accel = vec![DVec2::ZERO; n];
        self.inv_mass = world.particles().mass.iter().map(|m| 1.0 / m).collect();
        self.min_radius = world
            .particles()
            .radius
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        self.recycler.setup(world)?;
        self.neighbors.build(world);
        self.compute_accelerations(world);
        Ok(())
    }

    fn heap_bytes(&self) -> usize {
        self.accel.capacity() * 16
            + self.inv_mass.capacity() * 8
            + self.neighbors.heap_bytes()
            + self.recycler.heap_bytes()
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        let state = MdState {
            accel: self.accel.clone(),
            neighbors: self.neighbors.clone(),
            waiting: self.recycler.save_waiting(),
            step: self.step,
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
        // the list as it was: rebuilding it now would change the order in
        // which forces are summed, and so the last bits of every result
        self.neighbors = s.neighbors;
        self.neighbors.index_walls(world);
        self.recycler.restore_waiting(s.waiting, n)?;
        self.step = s.step;
        Ok(())
    }

    fn step(&mut self, world: &mut World, rng: &mut SimRng, events: &mut Events) -> Result<()> {
        self.step += 1;
        let dt = self.dt;
        let mut rebuild = false;
        self.recycler
            .retry_waiting(world, rng, events, |_| rebuild = true);

        let stale = self.kick_and_drift(world)?;

        // exits and reinjection, in index order
        for k in 0..self.leaving.len() {
            rebuild = true;
            self.recycler
                .recycle(self.leaving[k] as usize, world, rng, events);
        }

        if rebuild || stale {
            self.neighbors.build(world);
        }
        self.compute_accelerations(world);

        // second half kick
        let p = world.particles_mut();
        for i in 0..p.len() {
            if p.state[i] == ParticleState::Active {
                p.velocity[i] += self.accel[i] * (0.5 * dt);
            }
        }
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

impl<C: ?Sized + ContactLaw> MdDynamics<C> {
    /// The accelerations the integrator uses now.
    pub fn accelerations(&self) -> &[DVec2] {
        &self.accel
    }
}

/// Accelerations as the integrator computes them — Verlet list, cell lists
/// for the walls — from the world's current state (for tests).
pub fn list_accelerations(world: &mut World, model: &MolecularDynamics) -> Vec<DVec2> {
    let mut md =
        MdDynamics::<dyn ContactLaw>::new(model.contact.clone(), model, Recycler::closed());
    md.accel = vec![DVec2::ZERO; world.len()];
    md.inv_mass = world.particles().mass.iter().map(|m| 1.0 / m).collect();
    md.neighbors.build(world);
    md.compute_accelerations(world);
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
}
