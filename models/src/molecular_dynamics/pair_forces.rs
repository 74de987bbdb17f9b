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

/// Whether two discs whose centres are `d` apart (minimum image) and whose
/// radii sum to `reach` touch. Two at the same place do not (no normal).
#[inline(always)]
fn touches(d: DVec2, reach: f64) -> bool {
    let r2 = d.length_squared();
    r2 < reach * reach && r2 > 0.0
}

/// A touching pair of the list: row `i`, partner `j`.
#[derive(Clone, Copy, Default)]
struct Pair {
    i: u32,
    j: u32,
}

/// The touching pairs of a run of rows, packed: each pair, and its
/// separation `(dx, dy)`, which [`normals`] turns into the unit normal,
/// with the distance in `dist`.
#[derive(Default)]
pub(super) struct Packed {
    pairs: Vec<Pair>,
    dx: Vec<f64>,
    dy: Vec<f64>,
    dist: Vec<f64>,
}

impl Packed {
    /// Room for `n` pairs.
    fn reserve(&mut self, n: usize) {
        if self.pairs.len() < n {
            self.pairs.resize(n, Pair::default());
            self.dx.resize(n, 0.0);
            self.dy.resize(n, 0.0);
            self.dist.resize(n, 0.0);
        }
    }

    pub(super) fn heap_bytes(&self) -> usize {
        self.pairs.capacity() * std::mem::size_of::<Pair>()
            + (self.dx.capacity() + self.dy.capacity() + self.dist.capacity()) * 8
    }
}

/// For each separation `(dx, dy)`: its length into `dist`, and the unit
/// normal `(dx, dy) / dist` in its place. The square root and the division
/// are a pair's slowest operations; here they run on two or four pairs at
/// once (SSE2, or AVX where the processor has it), each lane the same
/// operation as one at a time, so the same bits.
fn normals(dx: &mut [f64], dy: &mut [f64], dist: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the processor has AVX
        unsafe { normals_avx(dx, dy, dist) };
        return;
    }
    normals_here(dx, dy, dist);
}

#[inline(always)]
fn normals_here(dx: &mut [f64], dy: &mut [f64], dist: &mut [f64]) {
    for ((x, y), d) in dx.iter_mut().zip(dy.iter_mut()).zip(dist.iter_mut()) {
        // DVec2::length_squared's order of operations
        let r = (*x * *x + *y * *y).sqrt();
        *d = r;
        *x /= r;
        *y /= r;
    }
}

/// [`normals_here`] compiled for AVX.
///
/// # Safety
/// The processor has AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn normals_avx(dx: &mut [f64], dy: &mut [f64], dist: &mut [f64]) {
    normals_here(dx, dy, dist);
}

/// The pair forces of the rows `rows`: adds each row's sum to its entry of
/// `row_sum` (which starts at row `rows.start`), and calls `each(j, F)` for
/// every touching pair, rows ascending, partners ascending.
///
/// Three passes over the run of rows. First every entry is tested and the
/// touching ones are packed into `packed`, with their separations, without
/// a branch (about a third of a list's pairs are inside its skin but
/// apart, and a branch on them mispredicts). Then the normals of all of
/// them ([`normals`]), then their forces, in one loop over the whole run,
/// not row by row: a loop per row would end on a mispredicted branch at
/// each particle, and each throws away the pairs the processor had started
/// (1.24× on the MD hopper; BENCHMARKS.md).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rows_forces<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    rows: std::ops::Range<usize>,
    (x, v): (&[DVec2], &[DVec2]),
    r: impl Radius,
    image: &impl Fn(DVec2) -> DVec2,
    packed: &mut Packed,
    row_sum: &mut [DVec2],
    mut each: impl FnMut(usize, DVec2),
) {
    let first = rows.start;
    let most = list.entries_of(rows.clone());
    packed.reserve(most);
    let Packed {
        pairs,
        dx,
        dy,
        dist,
    } = packed;
    let (pairs, dx, dy) = (&mut pairs[..most], &mut dx[..most], &mut dy[..most]);
    // The accesses below skip their bounds checks (12% of the MD step):
    // every entry of a list is below its number of rows, which `check`
    // asserts is at most the length of the arrays (NeighborList's
    // invariant: `build` takes the entries from the grid, a restored list
    // is checked by `fits`); `m` counts kept entries.
    let mut m = 0;
    for i in rows {
        let row = list.of(i);
        debug_assert!(row.iter().all(|&j| (j as usize) < x.len()));
        // SAFETY: i < rows <= x.len() = r.len() (`check`)
        let (xi, ri) = unsafe { (*x.get_unchecked(i), r.of(i)) };
        for &j in row {
            // SAFETY: j < rows <= x.len() = r.len() (above)
            let (xj, rj) = unsafe { (*x.get_unchecked(j as usize), r.of(j as usize)) };
            let d = image(xi - xj);
            // SAFETY: m is at most the entries seen before this one, so
            // m < most = the arrays' length
            unsafe {
                *pairs.get_unchecked_mut(m) = Pair { i: i as u32, j };
                *dx.get_unchecked_mut(m) = d.x;
                *dy.get_unchecked_mut(m) = d.y;
            }
            // kept when it touches, overwritten by the next entry otherwise
            m += touches(d, ri + rj) as usize;
        }
    }
    let (dx, dy, dist) = (&mut dx[..m], &mut dy[..m], &mut dist[..m]);
    normals(dx, dy, dist);
    // the running sum of the current row, in a register: `row_sum[i] +=`
    // would wait on its own store at each pair of a row
    let (mut sum, mut row) = (DVec2::ZERO, u32::MAX);
    for (((&Pair { i, j }, &nx), &ny), &dist) in pairs[..m].iter().zip(&*dx).zip(&*dy).zip(&*dist) {
        let normal = DVec2::new(nx, ny);
        let (i, j) = (i as usize, j as usize);
        // SAFETY: i, j < rows <= v.len() = r.len() (above)
        let (dv, reach) = unsafe { (*v.get_unchecked(i) - *v.get_unchecked(j), r.of(i) + r.of(j)) };
        let fv = normal * contact.normal_force(reach - dist, reach, dv.dot(normal), 1.0);
        // 0 + F at a row's first pair, as `row_sum` starts at 0: the same
        // sums in the same order (a mask, not a branch: rows end at random)
        sum = restart_unless(sum, row == i as u32) + fv;
        row = i as u32;
        row_sum[i - first] = sum;
        each(j, fv);
    }
}

/// `v` when `keep`, else `+0` (bit masks: no branch).
#[inline(always)]
fn restart_unless(v: DVec2, keep: bool) -> DVec2 {
    let mask = (keep as u64).wrapping_neg();
    DVec2::new(
        f64::from_bits(v.x.to_bits() & mask),
        f64::from_bits(v.y.to_bits() & mask),
    )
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

/// Working arrays of [`add_pair_forces`], kept between steps.
#[derive(Default)]
pub(super) struct FlatScratch {
    touching: Packed,
    row_sum: Vec<DVec2>,
}

impl FlatScratch {
    pub(super) fn heap_bytes(&self) -> usize {
        self.touching.heap_bytes() + self.row_sum.capacity() * std::mem::size_of::<DVec2>()
    }
}

/// Adds the contact force of every touching pair of `list` to `force`
/// (`+F` on `i`, `−F` on `j`), on this thread: every `−F` as it comes
/// (rows ascending), then each row's sum.
pub(super) fn add_pair_forces<C: ?Sized + ContactLaw>(
    contact: &C,
    list: &NeighborList,
    discs: Discs,
    periodic: Option<&Periodic>,
    force: &mut [DVec2],
    s: &mut FlatScratch,
) {
    check(list, discs, force);
    let xv = (discs.x, discs.v);
    let n = list.rows();
    s.row_sum.clear();
    s.row_sum.resize(n, DVec2::ZERO);
    let (touching, row_sum) = (&mut s.touching, &mut s.row_sum[..]);
    specialised!(periodic, discs, |image, radius| {
        rows_forces(
            contact,
            list,
            0..n,
            xv,
            radius,
            image,
            touching,
            row_sum,
            |j, fv| {
                // SAFETY: j is an entry of the list, below rows <= force.len()
                *unsafe { force.get_unchecked_mut(j) } -= fv
            },
        )
    });
    for (f, sum) in force.iter_mut().zip(row_sum.iter()) {
        *f += *sum;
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
    /// Each block of rows' touching pairs.
    packed: Vec<Packed>,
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
            + self.packed.iter().map(Packed::heap_bytes).sum::<usize>()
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
    s.packed.resize_with(blocks, Packed::default);
    s.buckets
        .par_chunks_mut(blocks.max(1))
        .zip(s.row_sum.par_chunks_mut(per))
        .zip(s.packed.par_iter_mut())
        .enumerate()
        .for_each(|(b, ((files, sums), packed))| {
            files.iter_mut().for_each(Vec::clear);
            sums.fill(DVec2::ZERO);
            let rows = b * per..b * per + sums.len();
            rows_forces(
                contact,
                list,
                rows,
                xv,
                radius,
                image,
                packed,
                sums,
                |j, fv| files[j / per].push((j as u32, fv)),
            );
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
    use super::*;

    /// Separations of every size a contact has, and some it never has.
    fn separations() -> (Vec<f64>, Vec<f64>) {
        let scales = [1.0, 0.3, 1e-3, 1e-9, 7.5];
        (0..1001)
            .map(|k| {
                let s = scales[k % scales.len()];
                let a = ((k * 7919) % 1009) as f64 / 1009.0 - 0.5;
                let b = ((k * 104_729) % 1013) as f64 / 1013.0 - 0.5;
                (a * s, b * s)
            })
            .unzip()
    }

    #[test]
    fn the_normals_are_those_of_one_pair_at_a_time_bit_for_bit() {
        let (mut dx, mut dy) = separations();
        let (x0, y0) = (dx.clone(), dy.clone());
        let mut dist = vec![0.0; dx.len()];
        normals(&mut dx, &mut dy, &mut dist);
        for k in 0..dx.len() {
            let d = DVec2::new(x0[k], y0[k]);
            let r = d.length_squared().sqrt();
            let n = d / r;
            assert_eq!(
                (dist[k].to_bits(), dx[k].to_bits(), dy[k].to_bits()),
                (r.to_bits(), n.x.to_bits(), n.y.to_bits()),
                "separation {d}"
            );
        }
    }

    #[test]
    fn the_avx_normals_are_the_plain_ones_bit_for_bit() {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            let (mut ax, mut ay) = separations();
            let (mut bx, mut by) = (ax.clone(), ay.clone());
            let (mut ad, mut bd) = (vec![0.0; ax.len()], vec![0.0; ax.len()]);
            // SAFETY: the processor has AVX
            unsafe { normals_avx(&mut ax, &mut ay, &mut ad) };
            normals_here(&mut bx, &mut by, &mut bd);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                (bits(&ax), bits(&ay), bits(&ad)),
                (bits(&bx), bits(&by), bits(&bd))
            );
        }
    }
}
