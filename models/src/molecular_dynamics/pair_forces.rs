//! The pair-force loop over the Verlet list: the hottest loop of the MD.
//!
//! The sum for particle `k` is always taken in the same order: the forces
//! from partners `i < k` in ascending `i`, then the sum of its own row
//! (partners `j > k`, ascending) added at once. Pairs that do not touch add
//! nothing, so any list holding every touching pair gives the same bits —
//! and so do the two ways of running the loop here, on one thread
//! ([`add_pair_forces`]) and split over all threads
//! ([`add_pair_forces_split`]).

use discflow_core::grid::Periodic;
use discflow_core::{ContactLaw, DVec2};
use rayon::prelude::*;

use crate::neighbor_list::{NeighborList, per_task};

/// A pair of a row that touches, by its partner (the separation is
/// computed again from it: cheaper than storing it).
#[derive(Clone, Copy, Default)]
pub(super) struct Touching {
    j: u32,
}

/// The particles' positions, velocities and radii.
#[derive(Clone, Copy)]
pub(super) struct Discs<'a> {
    pub x: &'a [DVec2],
    pub v: &'a [DVec2],
    pub r: &'a [f64],
    /// `Some(r)` when every disc has radius `r` ([`same_radius`]).
    pub same_radius: Option<f64>,
}

/// The radius every disc has, if they all have the same.
pub(super) fn same_radius(r: &[f64]) -> Option<f64> {
    let first = *r.first()?;
    r.iter().all(|&x| x == first).then_some(first)
}

/// Where the pair loop reads a partner's radius: from the radii, or one
/// value for all. With one value the sum of two radii is the same for
/// every pair, and so is whatever the contact law computes from that sum
/// alone (the spring constant `k / d²` of the built-in law): the compiler
/// takes it out of the loop. The same operations on the same values, so
/// the same bits.
trait Radius: Copy {
    /// The radius of particle `j`.
    ///
    /// # Safety
    /// `j` is below the length of the radii.
    unsafe fn of(self, j: usize) -> f64;
}

impl Radius for &[f64] {
    #[inline(always)]
    unsafe fn of(self, j: usize) -> f64 {
        // SAFETY: the caller's
        unsafe { *self.get_unchecked(j) }
    }
}

#[derive(Clone, Copy)]
struct Same(f64);

impl Radius for Same {
    #[inline(always)]
    unsafe fn of(self, _: usize) -> f64 {
        self.0
    }
}

/// The forces of row `i`: calls `each(j, F)` for every touching pair in
/// row order and returns their sum, the force on `i`.
///
/// The row is scanned twice: first every entry is tested and the touching
/// ones are packed into `scratch` without a branch (about a third of a
/// list's pairs are inside its skin but apart, and a branch on them
/// mispredicts), then the forces of the packed ones are computed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_forces<C: ?Sized + ContactLaw>(
    contact: &C,
    i: usize,
    row: &[u32],
    (x, v): (&[DVec2], &[DVec2]),
    r: impl Radius,
    image: &impl Fn(DVec2) -> DVec2,
    scratch: &mut Vec<Touching>,
    mut each: impl FnMut(usize, DVec2),
) -> DVec2 {
    // SAFETY (radius): i < rows <= r.len() (`check`)
    let (xi, vi, ri) = (x[i], v[i], unsafe { r.of(i) });
    if scratch.len() < row.len() {
        scratch.resize(row.len(), Touching::default());
    }
    // The accesses below skip their bounds checks (12% of the MD step):
    // every entry of a list is below its number of rows, which `check`
    // asserts is at most the length of the arrays (NeighborList's
    // invariant: `build` takes the entries from the grid, a restored list
    // is checked by `fits`); `m` counts kept entries.
    debug_assert!(row.iter().all(|&j| (j as usize) < x.len()));
    let mut m = 0;
    for &j in row {
        let j = j as usize;
        // SAFETY: j < rows <= x.len() = r.len() (above)
        let (xj, rj) = unsafe { (*x.get_unchecked(j), r.of(j)) };
        let d = image(xi - xj);
        let reach = ri + rj;
        let r2 = d.length_squared();
        // SAFETY: m is at most the entries seen before this one, so
        // m < row.len() <= scratch.len()
        *unsafe { scratch.get_unchecked_mut(m) } = Touching { j: j as u32 };
        // kept when it touches, overwritten by the next entry otherwise
        m += (r2 < reach * reach && r2 > 0.0) as usize;
    }
    let mut fi = DVec2::ZERO;
    for t in &scratch[..m] {
        let j = t.j as usize;
        // SAFETY: j < rows <= x.len() = v.len() = r.len() (above)
        let (xj, vj, rj) = unsafe { (*x.get_unchecked(j), *v.get_unchecked(j), r.of(j)) };
        let d = image(xi - xj);
        let reach = ri + rj;
        let dist = d.length_squared().sqrt();
        let normal = d / dist;
        let f = contact.normal_force(reach - dist, reach, (vi - vj).dot(normal), 1.0);
        let fv = normal * f;
        fi += fv;
        each(j, fv);
    }
    fi
}

fn check(list: &NeighborList, d: Discs, force: &[DVec2]) {
    let n = d.x.len();
    assert!(d.v.len() == n && d.r.len() == n && force.len() == n && list.rows() <= n);
}

/// Calls `$go` with `image` and `radius` bound to the loop's minimum image
/// and radius reader, each case its own compiled loop.
macro_rules! specialised {
    ($periodic:expr, $discs:expr, |$image:ident, $radius:ident| $go:expr) => {
        match ($periodic, $discs.same_radius) {
            (Some(p), None) => {
                let ($image, $radius) = (&|d| p.image(d), $discs.r);
                $go
            }
            (Some(p), Some(r)) => {
                let ($image, $radius) = (&|d| p.image(d), Same(r));
                $go
            }
            (None, None) => {
                let ($image, $radius) = (&|d| d, $discs.r);
                $go
            }
            (None, Some(r)) => {
                let ($image, $radius) = (&|d| d, Same(r));
                $go
            }
        }
    };
}

/// Adds the contact force of every touching pair of `list` to `force`
/// (`+F` on `i`, `−F` on `j`), on this thread.
pub(super) fn add_pair_forces<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    discs: Discs,
    periodic: Option<&Periodic>,
    force: &mut [DVec2],
    scratch: &mut Vec<Touching>,
) {
    check(list, discs, force);
    let xv = (discs.x, discs.v);
    specialised!(periodic, discs, |image, radius| {
        rows(contact, list, xv, radius, image, force, scratch)
    })
}

#[inline(always)]
fn rows<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    xv: (&[DVec2], &[DVec2]),
    radius: impl Radius,
    image: &impl Fn(DVec2) -> DVec2,
    force: &mut [DVec2],
    scratch: &mut Vec<Touching>,
) {
    for i in 0..list.rows() {
        let fi = row_forces(
            contact,
            i,
            list.of(i),
            xv,
            radius,
            image,
            scratch,
            |j, fv| {
                // SAFETY: j is an entry of the list, below rows <= force.len()
                *unsafe { force.get_unchecked_mut(j) } -= fv
            },
        );
        force[i] += fi;
    }
}

/// Working arrays of [`add_pair_forces_split`], kept between steps: for
/// each block of rows and each block of partners, the touching pairs
/// `(j, F)` of those rows with partners there, in row order; and each
/// row's sum.
#[derive(Default)]
pub(super) struct SplitScratch {
    buckets: Vec<Vec<(u32, DVec2)>>,
    row_sum: Vec<DVec2>,
}

impl SplitScratch {
    pub(super) fn heap_bytes(&self) -> usize {
        let file = std::mem::size_of::<(u32, DVec2)>();
        self.buckets
            .iter()
            .map(|b| b.capacity() * file)
            .sum::<usize>()
            + self.buckets.capacity() * std::mem::size_of::<Vec<(u32, DVec2)>>()
            + self.row_sum.capacity() * std::mem::size_of::<DVec2>()
    }
}

/// [`add_pair_forces`] on all threads of the current pool, with the same
/// bits. The particles are cut into blocks of consecutive indices. First,
/// a task per block of rows computes its rows' pair forces — each row's
/// sum as on one thread — and files each force under the block of its
/// partner `j`. Then a task per block of partners takes, for each of its
/// particles, `0 − F(i1, k) − F(i2, k) …` from the files of the row blocks
/// in ascending order (so in ascending `i`), then adds the particle's own
/// row sum: the order of the one-thread loop. The same task then calls
/// `finish(first, forces)` on its block (particles `first, first + 1, …`),
/// so that what follows per particle costs no second pass over the
/// threads. `force` is overwritten (each task zeroes its block first).
pub(super) fn add_pair_forces_split<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    discs: Discs,
    periodic: Option<&Periodic>,
    force: &mut [DVec2],
    s: &mut SplitScratch,
    finish: impl Fn(usize, &mut [DVec2]) + Sync,
) {
    check(list, discs, force);
    let xv = (discs.x, discs.v);
    specialised!(periodic, discs, |image, radius| {
        split(contact, list, xv, radius, image, force, s, &finish)
    })
}

#[allow(clippy::too_many_arguments)]
fn split<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    xv: (&[DVec2], &[DVec2]),
    radius: impl Radius + Sync,
    image: &(impl Fn(DVec2) -> DVec2 + Sync),
    force: &mut [DVec2],
    s: &mut SplitScratch,
    finish: &(impl Fn(usize, &mut [DVec2]) + Sync),
) {
    let n = list.rows();
    let per = per_task(n.max(1));
    let blocks = n.div_ceil(per);
    s.buckets.resize_with(blocks * blocks, Vec::new);
    s.row_sum.resize(n, DVec2::ZERO);
    s.buckets
        .par_chunks_mut(blocks.max(1))
        .zip(s.row_sum.par_chunks_mut(per))
        .enumerate()
        .for_each(|(b, (files, sums))| {
            files.iter_mut().for_each(Vec::clear);
            let mut scratch = Vec::new();
            for (i, sum) in (b * per..).zip(sums) {
                *sum = row_forces(
                    contact,
                    i,
                    list.of(i),
                    xv,
                    radius,
                    image,
                    &mut scratch,
                    |j, fv| files[j / per].push((j as u32, fv)),
                );
            }
        });
    let (buckets, row_sum) = (&s.buckets, &s.row_sum);
    force.par_chunks_mut(per).enumerate().for_each(|(t, out)| {
        let first = t * per;
        out.iter_mut().for_each(|f| *f = DVec2::ZERO);
        for b in 0..blocks {
            for &(j, fv) in &buckets[b * blocks + t] {
                out[j as usize - first] -= fv;
            }
        }
        for (total, sum) in out.iter_mut().zip(&row_sum[first..]) {
            *total += *sum;
        }
        finish(first, out);
    });
}
