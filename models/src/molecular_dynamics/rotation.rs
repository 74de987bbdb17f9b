//! Rotating discs under a friction law: angular velocities and angles
//! (the model's real columns `omega` and `angle`), the contact histories,
//! and the force pass that gives forces and torques.
//!
//! A contact's history lives from the step its discs (or a disc and a
//! boundary piece) first touch to the step they part. The histories are
//! kept as one list sorted by contact — `(i, j)` with `i < j` for two
//! discs, `(i, piece)` for a disc and a boundary — and the force pass walks
//! the contacts in that order (rows of the Verlet list ascending, partners
//! ascending), so each looks its history up with one cursor and the new
//! list comes out sorted. No result depends on when the Verlet list is
//! rebuilt.

use discflow_core::columns::{ColumnKind, ColumnSpec, Hoomd};
use discflow_core::serde_json::Value;
use discflow_core::{ContactLaw, DVec2, FrictionLaw, NormalSpring, ParticleState, Result, World};
use serde::{Deserialize, Serialize};

use super::forces::{Fixed, ForceScratch};
use super::pair_forces::{Radius, Same};
use super::spin::Spin;
use crate::neighbor_list::NeighborList;

/// The angular velocity column's name.
pub const OMEGA: &str = "omega";
/// The angle column's name.
pub const ANGLE: &str = "angle";

/// The columns of rotating discs.
pub const COLUMNS: [ColumnSpec; 2] = [
    ColumnSpec {
        name: OMEGA,
        summary: "angular velocity about z, radians per time unit (counter-clockwise positive)",
        kind: ColumnKind::Real(Hoomd::AngularVelocity),
        views: &[],
    },
    ColumnSpec {
        name: ANGLE,
        summary: "angle turned about z since the disc entered, radians",
        kind: ColumnKind::Real(Hoomd::Angle),
        views: &[],
    },
];

/// One touching contact's history: disc `i`, and disc `j > i` or boundary
/// piece `j`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The disc whose row holds the contact.
    pub i: u32,
    /// Its partner: a disc, or a boundary piece.
    pub j: u32,
    /// The friction law's history values.
    pub history: [f64; 2],
}

/// The histories of one kind of contact (disc–disc or disc–boundary): those
/// of the last force pass, and the list the current one fills.
#[derive(Debug, Clone, Default)]
struct Histories {
    old: Vec<Contact>,
    new: Vec<Contact>,
    cursor: usize,
}

impl Histories {
    fn start(&mut self) {
        self.new.clear();
        self.cursor = 0;
    }

    /// The history of contact `(i, j)` ([`lookup`]).
    #[inline(always)]
    fn of(&mut self, i: u32, j: u32) -> [f64; 2] {
        lookup(&self.old, &mut self.cursor, i, j)
    }

    #[inline(always)]
    fn keep(&mut self, i: u32, j: u32, history: [f64; 2]) {
        self.new.push(Contact { i, j, history });
    }

    fn finish(&mut self) {
        std::mem::swap(&mut self.old, &mut self.new);
    }

    fn heap_bytes(&self) -> usize {
        (self.old.capacity() + self.new.capacity()) * std::mem::size_of::<Contact>()
    }
}

/// The history of contact `(i, j)` in the sorted list `old`, 0 for one
/// that has just formed; asked in ascending `(i, j)` within a pass, from
/// where the last ask left `cursor`.
#[inline(always)]
fn lookup(old: &[Contact], cursor: &mut usize, i: u32, j: u32) -> [f64; 2] {
    let key = (u64::from(i) << 32) | u64::from(j);
    let at = |c: &Contact| (u64::from(c.i) << 32) | u64::from(c.j);
    let mut c = *cursor;
    while c < old.len() && at(&old[c]) < key {
        c += 1;
    }
    *cursor = c;
    match old.get(c) {
        Some(h) if at(h) == key => h.history,
        _ => [0.0; 2],
    }
}

/// Rotating discs under the friction law `F`.
pub struct Rotation<F: ?Sized + FrictionLaw> {
    law: Box<F>,
    /// Each disc's `1 / I`, `I = m d² / 8`.
    inv_inertia: Vec<f64>,
    /// Each disc's angular acceleration from the last force pass.
    alpha: Vec<f64>,
    pairs: Histories,
    walls: Histories,
}

/// What a checkpoint keeps of [`Rotation`].
#[derive(Serialize, Deserialize)]
struct RotationState {
    alpha: Vec<f64>,
    pairs: Vec<Contact>,
    walls: Vec<Contact>,
}

impl<F: ?Sized + FrictionLaw> Rotation<F> {
    /// Rotation under `law`.
    pub fn new(law: Box<F>) -> Self {
        Self {
            law,
            inv_inertia: Vec::new(),
            alpha: Vec::new(),
            pairs: Histories::default(),
            walls: Histories::default(),
        }
    }

    /// The disc–disc contacts of the last force pass, sorted.
    pub fn pair_contacts(&self) -> &[Contact] {
        &self.pairs.old
    }

    /// The disc–boundary contacts of the last force pass, sorted.
    pub fn wall_contacts(&self) -> &[Contact] {
        &self.walls.old
    }
}

/// The normal law's spring at a contact of diameter `d`; a law without one
/// is refused at load when the friction law needs it.
#[inline(always)]
fn spring_of<C: ?Sized + ContactLaw>(contact: &C, d: f64) -> NormalSpring {
    contact.stiffness_and_damping(d).unwrap_or(NormalSpring {
        stiffness: 0.0,
        damping: 0.0,
    })
}

impl<F: ?Sized + FrictionLaw> Spin for Rotation<F> {
    fn setup(&mut self, world: &World) {
        let p = world.particles();
        self.inv_inertia = (0..p.len())
            .map(|i| 8.0 / (p.mass[i] * p.diameter[i] * p.diameter[i]))
            .collect();
        self.alpha = vec![0.0; p.len()];
        self.pairs = Histories::default();
        self.walls = Histories::default();
    }

    /// Every touching pair of the list and every boundary contact: the
    /// normal force of the contact law, the tangential force and rolling
    /// resistance of the friction law, and their torques. One thread: the
    /// histories are one sorted list (`parallel` splits only the rest of
    /// the step).
    fn accelerations<C: ?Sized + ContactLaw>(
        &mut self,
        contact: &C,
        neighbors: &NeighborList,
        world: &World,
        fixed: &Fixed,
        acc: &mut [DVec2],
        _scratch: &mut ForceScratch,
        _parallel: bool,
        dt: f64,
    ) {
        let p = world.particles();
        let omega = p.columns.real(OMEGA).unwrap_or(&[]);
        let n = p.len();
        // what the unchecked accesses of the pair pass rely on (with the
        // list's invariant: every entry is below its number of rows)
        assert!(
            p.position.len() == n
                && p.velocity.len() == n
                && p.radius.len() == n
                && omega.len() == n
                && acc.len() == n
                && self.alpha.len() == n
                && neighbors.rows() <= n
        );
        acc.iter_mut().for_each(|a| *a = DVec2::ZERO);
        self.alpha.iter_mut().for_each(|t| *t = 0.0);
        let pass = PairPass {
            contact,
            law: &*self.law,
            neighbors,
            x: &p.position,
            v: &p.velocity,
            omega,
            dt,
        };
        self.pairs.start();
        let (force, torque, pairs) = (&mut *acc, &mut self.alpha, &mut self.pairs);
        match (world.grid().layout().periodicity(), fixed.same_radius) {
            (Some(q), None) => pass.run(&|d| q.image(d), &p.radius[..], force, torque, pairs),
            (Some(q), Some(r)) => pass.run(&|d| q.image(d), Same(r), force, torque, pairs),
            (None, None) => pass.run(&|d| d, &p.radius[..], force, torque, pairs),
            (None, Some(r)) => pass.run(&|d| d, Same(r), force, torque, pairs),
        }
        self.pairs.finish();

        let law = &*self.law;
        let rolls = law.resists_rolling();
        let (x, v, r) = (&p.position, &p.velocity, &p.radius);
        let torque = &mut self.alpha;
        let scene = world.scene();
        let walls = &mut self.walls;
        walls.start();
        for k in 0..neighbors.wall_rows() {
            let (i, pieces) = neighbors.wall_row(k);
            let (xi, vi, ri, wi) = (x[i], v[i], r[i], omega[i]);
            let (mut f, mut tau) = (DVec2::ZERO, 0.0);
            scene.contacts_among_ids_keyed(pieces, xi, ri, |piece, s, damping| {
                // the mirror image: overlap 2 delta, approach speed 2 v·n,
                // and its spring and dashpot
                let normal = s.normal;
                let tangent = normal.perp();
                let f_n = contact.normal_force(
                    2.0 * (ri - s.distance),
                    2.0 * ri,
                    2.0 * vi.dot(normal),
                    damping,
                );
                let own = spring_of(contact, 2.0 * ri);
                let spring = NormalSpring {
                    stiffness: 2.0 * own.stiffness,
                    damping: 2.0 * own.damping * damping,
                };
                let v_t = vi.dot(tangent) - ri * wi;
                let mut h = walls.of(i as u32, piece);
                let f_t = law.tangential_force(&mut h, v_t, f_n, spring, dt);
                f += normal * f_n + tangent * f_t;
                tau -= ri * f_t;
                if rolls {
                    tau += ri * law.rolling_force(&mut h, ri * wi, f_n, spring, dt);
                }
                walls.keep(i as u32, piece, h);
            });
            acc[i] += f;
            torque[i] += tau;
        }
        walls.finish();

        let g = DVec2::new(0.0, fixed.gravity);
        for i in 0..n {
            if p.state[i] == ParticleState::Active {
                acc[i] = acc[i] * fixed.inv_mass[i] - g;
                torque[i] *= self.inv_inertia[i];
            } else {
                torque[i] = 0.0;
            }
        }
    }

    fn kick_and_turn(&mut self, world: &mut World, dt: f64) {
        let p = world.particles_mut();
        let (columns, state) = (&mut p.columns, &p.state);
        // the angles live beside the spins: take them out to change both
        let Ok(mut angle) = columns.take_real(ANGLE) else {
            return;
        };
        if let Ok(omega) = columns.real_mut(OMEGA) {
            for (((w, t), a), s) in omega.iter_mut().zip(&mut angle).zip(&self.alpha).zip(state) {
                if *s == ParticleState::Active {
                    *w += a * (0.5 * dt);
                    *t += *w * dt;
                }
            }
        }
        columns.put_real(ANGLE, angle);
    }

    fn kick(&mut self, world: &mut World, dt: f64) {
        let p = world.particles_mut();
        let (columns, state) = (&mut p.columns, &p.state);
        if let Ok(omega) = columns.real_mut(OMEGA) {
            for ((w, a), s) in omega.iter_mut().zip(&self.alpha).zip(state) {
                if *s == ParticleState::Active {
                    *w += a * (0.5 * dt);
                }
            }
        }
    }

    /// A disc that leaves keeps its spin and angle, as it keeps its
    /// velocity (a reinjection moves it, nothing more); its contacts end.
    fn left(&mut self, _world: &mut World, i: usize) {
        let i = i as u32;
        self.pairs.old.retain(|c| c.i != i && c.j != i);
        self.walls.old.retain(|c| c.i != i);
    }

    fn save(&self) -> Result<Option<Value>> {
        let state = RotationState {
            alpha: self.alpha.clone(),
            pairs: self.pairs.old.clone(),
            walls: self.walls.old.clone(),
        };
        discflow_core::checkpoint::save_state(&state).map(Some)
    }

    fn restore(&mut self, saved: Option<Value>, n: usize) -> Result<()> {
        let Some(saved) = saved else {
            return Err(discflow_core::checkpoint::mismatch(
                "the checkpoint holds discs that do not rotate, the scenario's rotate (friction)",
            ));
        };
        let s: RotationState = discflow_core::checkpoint::load_state("rotation", saved)?;
        let fits = s.alpha.len() == n
            && s.pairs.iter().all(|c| c.i < c.j && (c.j as usize) < n)
            && s.walls.iter().all(|c| (c.i as usize) < n)
            && s.pairs
                .windows(2)
                .all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j))
            && s.walls
                .windows(2)
                .all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j));
        if !fits {
            return Err(discflow_core::checkpoint::mismatch(format!(
                "the saved rotation state is not for {n} particles"
            )));
        }
        self.alpha = s.alpha;
        self.pairs.old = s.pairs;
        self.walls.old = s.walls;
        Ok(())
    }

    fn heap_bytes(&self) -> usize {
        (self.inv_inertia.capacity() + self.alpha.capacity()) * 8
            + self.pairs.heap_bytes()
            + self.walls.heap_bytes()
    }
}

/// The disc–disc part of the frictional force pass.
struct PairPass<'a, C: ?Sized, F: ?Sized> {
    contact: &'a C,
    law: &'a F,
    neighbors: &'a NeighborList,
    x: &'a [DVec2],
    v: &'a [DVec2],
    omega: &'a [f64],
    dt: f64,
}

impl<C: ?Sized + ContactLaw, F: ?Sized + FrictionLaw> PairPass<'_, C, F> {
    /// Adds every touching pair's force and torque, compiled for AVX where
    /// the processor has it (detected at run time; the same operations in
    /// the same order either way, so the same bits), as the frictionless
    /// pair loop is.
    #[inline(always)]
    fn run(
        &self,
        image: &impl Fn(DVec2) -> DVec2,
        r: impl Radius,
        force: &mut [DVec2],
        torque: &mut [f64],
        pairs: &mut Histories,
    ) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the processor has AVX
            return unsafe { self.run_avx(image, r, force, torque, pairs) };
        }
        self.run_here(image, r, force, torque, pairs)
    }

    /// [`PairPass::run_here`] compiled for AVX.
    ///
    /// # Safety
    /// The processor has AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn run_avx(
        &self,
        image: &impl Fn(DVec2) -> DVec2,
        r: impl Radius,
        force: &mut [DVec2],
        torque: &mut [f64],
        pairs: &mut Histories,
    ) {
        self.run_here(image, r, force, torque, pairs)
    }

    #[inline(always)]
    fn run_here(
        &self,
        image: &impl Fn(DVec2) -> DVec2,
        r: impl Radius,
        force: &mut [DVec2],
        torque: &mut [f64],
        pairs: &mut Histories,
    ) {
        let (x, v, omega, law, contact, dt) =
            (self.x, self.v, self.omega, self.law, self.contact, self.dt);
        let rolls = law.resists_rolling();
        // the histories in locals, so that the loop keeps them in registers
        let old = std::mem::take(&mut pairs.old);
        let mut new = std::mem::take(&mut pairs.new);
        new.reserve(old.len() + old.len() / 8 + 16);
        let mut cursor = 0;
        for i in 0..self.neighbors.rows() {
            // SAFETY: i < rows <= n, the length of every array (asserted by
            // the caller); every entry j of a row is below rows (the list's
            // invariant)
            let (xi, vi, ri, wi) = unsafe {
                (
                    *x.get_unchecked(i),
                    *v.get_unchecked(i),
                    r.of(i),
                    *omega.get_unchecked(i),
                )
            };
            // row i's own sums, added once after its last pair (its
            // partners come after it, so nothing else adds to i meanwhile)
            let (mut f_i, mut tau_i) = (DVec2::ZERO, 0.0);
            for &j in self.neighbors.of(i) {
                let j = j as usize;
                debug_assert!(j < x.len());
                // SAFETY: as above
                let (xj, rj) = unsafe { (*x.get_unchecked(j), r.of(j)) };
                let d = image(xi - xj);
                let reach = ri + rj;
                let r2 = d.length_squared();
                if !(r2 < reach * reach && r2 > 0.0) {
                    continue;
                }
                // SAFETY: as above
                let (vj, wj) = unsafe { (*v.get_unchecked(j), *omega.get_unchecked(j)) };
                let dist = r2.sqrt();
                let normal = d / dist;
                let tangent = normal.perp();
                let dv = vi - vj;
                let f_n = contact.normal_force(reach - dist, reach, dv.dot(normal), 1.0);
                let spring = spring_of(contact, reach);
                let v_t = dv.dot(tangent) - (ri * wi + rj * wj);
                let mut h = lookup(&old, &mut cursor, i as u32, j as u32);
                let f_t = law.tangential_force(&mut h, v_t, f_n, spring, dt);
                let f = normal * f_n + tangent * f_t;
                let mut tau_j = -rj * f_t;
                tau_i -= ri * f_t;
                if rolls {
                    let reduced = ri * rj / reach;
                    let f_r = law.rolling_force(&mut h, reduced * (wi - wj), f_n, spring, dt);
                    tau_i += reduced * f_r;
                    tau_j -= reduced * f_r;
                }
                f_i += f;
                // SAFETY: j < n (above)
                unsafe {
                    *force.get_unchecked_mut(j) -= f;
                    *torque.get_unchecked_mut(j) += tau_j;
                }
                new.push(Contact {
                    i: i as u32,
                    j: j as u32,
                    history: h,
                });
            }
            // SAFETY: i < n (above)
            unsafe {
                *force.get_unchecked_mut(i) += f_i;
                *torque.get_unchecked_mut(i) += tau_i;
            }
        }
        (pairs.old, pairs.new) = (old, new);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn c(i: u32, j: u32, h: f64) -> Contact {
        Contact {
            i,
            j,
            history: [h, -h],
        }
    }

    #[test]
    fn histories_are_found_in_order_and_new_contacts_start_at_zero() {
        let old = [c(0, 3, 1.0), c(0, 7, 2.0), c(2, 1, 3.0), c(5, 6, 4.0)];
        let mut cursor = 0;
        // (0, 3) kept, (0, 5) new, (0, 7) kept, (2, 1) opened (skipped),
        // (4, 9) new, (5, 6) kept, (9, 0) new past the end
        let asks = [(0, 3), (0, 5), (0, 7), (4, 9), (5, 6), (9, 0)];
        let got: Vec<f64> = asks
            .iter()
            .map(|&(i, j)| lookup(&old, &mut cursor, i, j)[0])
            .collect();
        assert_eq!(got, [1.0, 0.0, 2.0, 0.0, 4.0, 0.0]);
        assert_eq!(cursor, old.len());
        // a partner index above 2^16 keeps the order of the pair
        let wide = [c(1, 70_000, 5.0), c(2, 0, 6.0)];
        let mut cursor = 0;
        assert_eq!(lookup(&wide, &mut cursor, 1, 70_000)[0], 5.0);
        assert_eq!(lookup(&wide, &mut cursor, 2, 0)[1], -6.0);
    }
}
