//! The pair-force loop over the Verlet list: the hottest loop of the MD.
//!
//! The sum for particle `k` is always taken in the same order: the forces
//! from partners `i < k` in ascending `i`, then the sum of its own row
//! (partners `j > k`, ascending) added at once. Pairs that do not touch add
//! nothing, so any list holding every touching pair gives the same bits —
//! and so do the two ways of running the loop here, on one thread
//! ([`add_pair_forces`]) and split over all threads
//! ([`add_pair_forces_split`]), both over runs of rows ([`rows_forces`]).

use discflow_core::grid::Periodic;
use discflow_core::{ContactLaw, DVec2};
use rayon::prelude::*;

use crate::neighbor_list::{NeighborList, per_task};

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
pub(super) trait Radius: Copy {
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
pub(super) struct Same(pub(super) f64);

impl Radius for Same {
    #[inline(always)]
    unsafe fn of(self, _: usize) -> f64 {
        self.0
    }
}

/// Whether two discs whose centres are `d` apart (minimum image) and whose
/// radii sum to `reach` touch. Two at the same place do not (no normal).
#[inline(always)]
fn touches(d: DVec2, reach: f64) -> bool {
    let r2 = d.length_squared();
    r2 < reach * reach && r2 > 0.0
}

/// Where [`rows_forces`] puts what it computes: the force `F` of each
/// touching pair (row `i`, partner `j`), on the partner's side as `−F`,
/// and each row's sum, on the row's side.
trait PairSink {
    /// A touching pair's force `F` on its row particle, for partner `j`.
    fn pair(&mut self, j: usize, f: DVec2);
    /// The sum of row `i`'s forces, after its last pair (`+0` for a row
    /// with none).
    fn row(&mut self, i: usize, sum: DVec2);
}

/// The pair forces of the rows `rows`, a row at a time, partners
/// ascending: `sink.pair(j, F)` for each touching pair, then
/// `sink.row(i, sum)` (the sum starting at `0 + F`).
///
/// One pass with a branch on whether a pair touches, compiled for AVX
/// where the processor has it (detected at run time): the same operations
/// in the same order either way, so the same bits. In the three-operand
/// AVX encoding this plain loop beat every branch-free arrangement of the
/// same work in the SSE2 one (packing the touching pairs first, their
/// normals in SIMD lanes, one loop over all rows): 1.2× on the MD hopper
/// (BENCHMARKS.md).
#[inline(always)]
fn rows_forces<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    rows: std::ops::Range<usize>,
    xv: (&[DVec2], &[DVec2]),
    r: impl Radius,
    image: &impl Fn(DVec2) -> DVec2,
    sink: &mut impl PairSink,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX
        return unsafe { rows_forces_avx(contact, list, rows, xv, r, image, sink) };
    }
    rows_forces_here(contact, list, rows, xv, r, image, sink)
}

/// [`rows_forces_here`] compiled for AVX.
///
/// # Safety
/// The processor has AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn rows_forces_avx<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    rows: std::ops::Range<usize>,
    xv: (&[DVec2], &[DVec2]),
    r: impl Radius,
    image: &impl Fn(DVec2) -> DVec2,
    sink: &mut impl PairSink,
) {
    rows_forces_here(contact, list, rows, xv, r, image, sink)
}

#[inline(always)]
fn rows_forces_here<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    rows: std::ops::Range<usize>,
    (x, v): (&[DVec2], &[DVec2]),
    r: impl Radius,
    image: &impl Fn(DVec2) -> DVec2,
    sink: &mut impl PairSink,
) {
    // The accesses below skip their bounds checks (12% of the MD step):
    // every entry of a list is below its number of rows, which `check`
    // asserts is at most the length of the arrays (NeighborList's
    // invariant: `build` takes the entries from the grid, a restored list
    // is checked by `fits`).
    for i in rows {
        let row = list.of(i);
        debug_assert!(row.iter().all(|&j| (j as usize) < x.len()));
        // SAFETY: i < rows <= x.len() = v.len() = r.len() (`check`)
        let (xi, vi, ri) = unsafe { (*x.get_unchecked(i), *v.get_unchecked(i), r.of(i)) };
        let mut sum = DVec2::ZERO;
        for &j in row {
            let j = j as usize;
            // SAFETY: j < rows <= x.len() = v.len() = r.len() (above)
            let (xj, vj, rj) = unsafe { (*x.get_unchecked(j), *v.get_unchecked(j), r.of(j)) };
            let d = image(xi - xj);
            let reach = ri + rj;
            if touches(d, reach) {
                let dist = d.length_squared().sqrt();
                let normal = d / dist;
                let fv =
                    normal * contact.normal_force(reach - dist, reach, (vi - vj).dot(normal), 1.0);
                sum += fv;
                sink.pair(j, fv);
            }
        }
        sink.row(i, sum);
    }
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
/// (`+F` on `i`, `−F` on `j`), on this thread: every `−F` as it comes
/// (rows ascending), and each row's sum after its last pair, when no later
/// row adds to that particle (a row's partners come after it).
pub(super) fn add_pair_forces<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    discs: Discs,
    periodic: Option<&Periodic>,
    force: &mut [DVec2],
) {
    /// Both sides added in place.
    struct InPlace<'a>(&'a mut [DVec2]);
    impl PairSink for InPlace<'_> {
        #[inline(always)]
        fn pair(&mut self, j: usize, f: DVec2) {
            // SAFETY: j is an entry of the list, below rows <= force.len()
            *unsafe { self.0.get_unchecked_mut(j) } -= f;
        }
        #[inline(always)]
        fn row(&mut self, i: usize, sum: DVec2) {
            // SAFETY: i < rows <= force.len()
            *unsafe { self.0.get_unchecked_mut(i) } += sum;
        }
    }
    check(list, discs, force);
    let xv = (discs.x, discs.v);
    let rows = 0..list.rows();
    let sink = &mut InPlace(force);
    specialised!(periodic, discs, |image, radius| {
        rows_forces(contact, list, rows, xv, radius, image, sink)
    });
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
    /// Each `−F` filed under its partner's block; each row's sum kept.
    struct Filed<'a> {
        files: &'a mut [Vec<(u32, DVec2)>],
        sums: &'a mut [DVec2],
        first: usize,
        per: usize,
    }
    impl PairSink for Filed<'_> {
        #[inline(always)]
        fn pair(&mut self, j: usize, f: DVec2) {
            self.files[j / self.per].push((j as u32, f));
        }
        #[inline(always)]
        fn row(&mut self, i: usize, sum: DVec2) {
            self.sums[i - self.first] = sum;
        }
    }
    s.buckets
        .par_chunks_mut(blocks.max(1))
        .zip(s.row_sum.par_chunks_mut(per))
        .enumerate()
        .for_each(|(b, (files, sums))| {
            files.iter_mut().for_each(Vec::clear);
            let (first, len) = (b * per, sums.len());
            let sink = &mut Filed {
                files,
                sums,
                first,
                per,
            };
            rows_forces(contact, list, first..first + len, xv, radius, image, sink);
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

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use discflow_core::geometry::{Primitive, Surface};
    use discflow_core::{Boundary, Particles, Scene, World};
    use serde::{Deserialize, Serialize};

    use super::*;
    use crate::LinearSpringDashpot;

    /// A floor far below: it only bounds the grid.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    struct PairTestFloor;

    #[typetag::serde]
    impl Boundary for PairTestFloor {
        fn surface(&self, p: DVec2) -> Surface {
            self.primitives().unwrap()[0].surface(p)
        }
        fn primitives(&self) -> Option<Vec<Primitive>> {
            Some(vec![Primitive::segment(
                DVec2::new(-30.0, -5.0),
                DVec2::new(30.0, -5.0),
            )])
        }
    }

    /// 900 discs of two sizes on a jittered lattice of spacing 0.9, so
    /// most neighbours overlap, some sit inside the skin apart, and a few
    /// are at the same place; velocities of both signs.
    fn pile() -> World {
        let n = 900;
        let d: Vec<f64> = (0..n).map(|i| if i % 3 == 0 { 1.4 } else { 1.0 }).collect();
        let m: Vec<f64> = d.iter().map(|d| d * d).collect();
        let scene = Scene::new(vec![Box::new(PairTestFloor)], 1.0, 1.4, 1.7).unwrap();
        let mut w = World::new(Arc::new(scene), Particles::new(d, m, vec![0; n]));
        let jitter = |k: usize, s: u64| ((k as u64 * s) % 1009) as f64 / 1009.0 - 0.5;
        for i in 0..n {
            let at = DVec2::new((i % 30) as f64 * 0.9, (i / 30) as f64 * 0.9);
            let p = if i % 97 == 5 {
                w.position(i - 1)
            } else {
                at + 0.4 * DVec2::new(jitter(i, 7919), jitter(i, 104_729))
            };
            w.activate(i, p);
            w.particles_mut().velocity[i] = 0.1 * DVec2::new(jitter(i, 31), jitter(i, 57));
        }
        w
    }

    /// Every call a sink gets, as bits.
    #[derive(Default, PartialEq, Debug)]
    struct Record(Vec<(bool, usize, u64, u64)>);

    impl PairSink for Record {
        fn pair(&mut self, j: usize, f: DVec2) {
            self.0.push((true, j, f.x.to_bits(), f.y.to_bits()));
        }
        fn row(&mut self, i: usize, sum: DVec2) {
            self.0.push((false, i, sum.x.to_bits(), sum.y.to_bits()));
        }
    }

    #[test]
    fn the_avx_pair_loop_makes_the_calls_of_the_plain_one_bit_for_bit() {
        let mut world = pile();
        let mut list = NeighborList::new(0.3);
        list.build(&mut world, false);
        let p = world.particles();
        let contact = LinearSpringDashpot {
            stiffness: 1.0,
            damping: 0.5,
        };
        let (xv, rows, image) = ((&p.position[..], &p.velocity[..]), 0..list.rows(), &|d| d);
        let mut plain = Record::default();
        rows_forces_here(
            &contact,
            &list,
            rows.clone(),
            xv,
            &p.radius[..],
            image,
            &mut plain,
        );
        let pairs = plain.0.iter().filter(|c| c.0).count();
        assert!(
            pairs > 1000,
            "only {pairs} touching pairs: the test proves little"
        );
        assert_eq!(plain.0.len() - pairs, list.rows(), "one sum a row");
        let mut same = Record::default();
        rows_forces_here(
            &contact,
            &list,
            rows.clone(),
            xv,
            Same(0.5),
            image,
            &mut same,
        );
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            let (mut avx, mut avx_same) = (Record::default(), Record::default());
            // SAFETY: the processor has AVX
            unsafe {
                rows_forces_avx(
                    &contact,
                    &list,
                    rows.clone(),
                    xv,
                    &p.radius[..],
                    image,
                    &mut avx,
                );
                rows_forces_avx(&contact, &list, rows, xv, Same(0.5), image, &mut avx_same);
            }
            assert_eq!(avx, plain);
            assert_eq!(avx_same, same);
        }
    }
}
