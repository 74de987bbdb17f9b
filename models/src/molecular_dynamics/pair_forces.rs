//! The pair-force loop over the Verlet list: the hottest loop of the MD.

use discflow_core::grid::Periodic;
use discflow_core::{ContactLaw, DVec2};

use crate::neighbor_list::NeighborList;

/// A pair of the list that touches: the partner, the separation `x_i − x_j`,
/// its squared length and the contact distance `r_i + r_j`.
#[derive(Clone, Copy, Default)]
pub(super) struct Touching {
    j: u32,
    d: DVec2,
    r2: f64,
    reach: f64,
}

/// Adds the contact force of every touching pair of `list` to `force`
/// (`+F` on `i`, `−F` on `j`).
///
/// The sum for particle `k` is always taken in the same order: the forces
/// from partners `i < k` in ascending `i`, then the sum of its own row
/// (partners `j > k`, ascending) added at once. Pairs that do not touch add
/// nothing, so any list holding every touching pair gives the same bits.
///
/// Each row is scanned twice: first every entry is tested and the touching
/// ones are packed into `scratch` without a branch (about a third of a
/// list's pairs are inside its skin but apart, and the branch on them
/// mispredicts), then the forces of the packed ones are computed.
pub(super) fn add_pair_forces<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    (x, v, r): (&[DVec2], &[DVec2], &[f64]),
    periodic: Option<&Periodic>,
    force: &mut [DVec2],
    scratch: &mut Vec<Touching>,
) {
    match periodic {
        Some(p) => rows(contact, list, (x, v, r), |d| p.image(d), force, scratch),
        None => rows(contact, list, (x, v, r), |d| d, force, scratch),
    }
}

#[inline(always)]
fn rows<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    (x, v, r): (&[DVec2], &[DVec2], &[f64]),
    image: impl Fn(DVec2) -> DVec2,
    force: &mut [DVec2],
    scratch: &mut Vec<Touching>,
) {
    let n = x.len();
    assert!(v.len() == n && r.len() == n && force.len() == n && list.rows() <= n);
    for i in 0..list.rows() {
        let (xi, vi, ri) = (x[i], v[i], r[i]);
        let row = list.of(i);
        if scratch.len() < row.len() {
            scratch.resize(row.len(), Touching::default());
        }
        let mut m = 0;
        for &j in row {
            let j = j as usize;
            let d = image(xi - x[j]);
            let reach = ri + r[j];
            let r2 = d.length_squared();
            scratch[m] = Touching {
                j: j as u32,
                d,
                r2,
                reach,
            };
            // kept when it touches, overwritten by the next entry otherwise
            m += (r2 < reach * reach && r2 > 0.0) as usize;
        }
        let mut fi = DVec2::ZERO;
        for t in &scratch[..m] {
            let j = t.j as usize;
            let dist = t.r2.sqrt();
            let normal = t.d / dist;
            let f = contact.normal_force(t.reach - dist, t.reach, (vi - v[j]).dot(normal), 1.0);
            let fv = normal * f;
            fi += fv;
            force[j] -= fv;
        }
        force[i] += fi;
    }
}
