//! Accelerations from the current state: pair contacts, boundary contacts,
//! gravity — on this thread or split over all threads, with the same bits.

use discflow_core::{ContactLaw, DVec2, ParticleState, World};

use super::pair_forces::{
    Discs, SplitScratch, add_pair_forces, add_pair_forces_split, same_radius,
};
use crate::neighbor_list::NeighborList;

/// Working arrays of the frictionless force pass, kept between steps.
#[derive(Default)]
pub struct ForceScratch {
    split: SplitScratch,
}

impl ForceScratch {
    pub(super) fn heap_bytes(&self) -> usize {
        self.split.heap_bytes()
    }
}

/// What the force pass reads of the particles that no step changes.
#[derive(Default)]
pub struct Fixed {
    /// Each particle's `1 / m`.
    pub(crate) inv_mass: Vec<f64>,
    /// `Some(r)` when every disc has radius `r`.
    pub(crate) same_radius: Option<f64>,
    /// `g`.
    pub(crate) gravity: f64,
}

impl Fixed {
    pub(super) fn of(world: &World, gravity: f64) -> Self {
        let p = world.particles();
        Self {
            inv_mass: p.mass.iter().map(|m| 1.0 / m).collect(),
            same_radius: same_radius(&p.radius),
            gravity,
        }
    }
}

/// Fills `acc` with every particle's acceleration: the pair forces from
/// the Verlet list, then the contacts of the particles the list found near
/// a boundary (mirror images), then `F/m − g` for the active ones.
/// `parallel`: on all threads of the current pool (the same bits).
pub(super) fn accelerations<C: ?Sized + ContactLaw>(
    contact: &C,
    neighbors: &NeighborList,
    world: &World,
    fixed: &Fixed,
    acc: &mut [DVec2],
    scratch: &mut ForceScratch,
    parallel: bool,
) {
    let p = world.particles();
    let discs = Discs {
        x: &p.position,
        v: &p.velocity,
        r: &p.radius,
        same_radius: fixed.same_radius,
    };
    let periodic = world.grid().layout().periodicity();
    let scene = world.scene();
    // the mirror-image contacts of wall row k, added to the pair force f
    let wall = |k: usize, mut f: DVec2| {
        let (i, pieces) = neighbors.wall_row(k);
        let (xi, vi, ri) = (discs.x[i], discs.v[i], discs.r[i]);
        scene.contacts_among_ids(pieces, xi, ri, |s, damping| {
            // the mirror image: overlap 2 delta, approach speed 2 v·n
            let delta = ri - s.distance;
            let vn = 2.0 * vi.dot(s.normal);
            f += s.normal * contact.normal_force(2.0 * delta, 2.0 * ri, vn, damping);
        });
        f
    };
    let (inv_mass, g) = (&fixed.inv_mass, DVec2::new(0.0, fixed.gravity));
    let weigh = |(a, (m, s)): (&mut DVec2, (&f64, &ParticleState))| {
        if *s == ParticleState::Active {
            *a = *a * *m - g;
        }
    };
    if parallel {
        // walls and F/m − g in the task that summed the block's pair forces
        let finish = |first: usize, out: &mut [DVec2]| {
            let rows =
                neighbors.wall_rows_before(first)..neighbors.wall_rows_before(first + out.len());
            for k in rows {
                let i = neighbors.wall_row(k).0;
                out[i - first] = wall(k, out[i - first]);
            }
            let own = inv_mass[first..].iter().zip(&p.state[first..]);
            out.iter_mut().zip(own).for_each(weigh);
        };
        add_pair_forces_split(
            contact,
            neighbors,
            discs,
            periodic,
            acc,
            &mut scratch.split,
            finish,
        );
    } else {
        acc.iter_mut().for_each(|a| *a = DVec2::ZERO);
        add_pair_forces(contact, neighbors, discs, periodic, acc);
        for k in 0..neighbors.wall_rows() {
            let i = neighbors.wall_row(k).0;
            acc[i] = wall(k, acc[i]);
        }
        acc.iter_mut()
            .zip(inv_mass.iter().zip(&p.state))
            .for_each(weigh);
    }
}
