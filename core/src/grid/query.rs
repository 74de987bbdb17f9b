//! The grid's questions: does a disc overlap any particle, and which
//! particles are near a point.
//!
//! Every disc that can touch a point lies in the 3 × 3 block of cells
//! around it. An overlap query reads one line of centres per cell and
//! tests the four at once against the largest radius in the grid (exact
//! for equal discs, a superset otherwise); only a hit looks up the slot's
//! own radius, and the moving disc's own slot is dropped by index.

use glam::DVec2;

use super::kernels::{block_order, line_hits, line_within};
#[cfg(target_arch = "x86_64")]
use super::kernels::{line_hits_avx, line_hits_image_avx};
use super::layout::{Periodic, neighbours};
use super::storage::{CellGrid, NONE, Slot};

impl CellGrid {
    /// Whether the disc of `radius` at `pos` overlaps the occupied slot
    /// `slot`, `length2` giving the squared length of the separation (the
    /// minimum image's in a periodic edge cell).
    #[inline(always)]
    fn slot_overlaps(
        &self,
        slot: usize,
        pos: DVec2,
        radius: f64,
        length2: impl Fn(DVec2) -> f64,
    ) -> bool {
        debug_assert!(slot < self.radius.len());
        // SAFETY: every caller passes a slot of an existing cell (of a line
        // the scan just read, or from `cell_slots`), and `lines` holds four
        // slots a line.
        let (line, r) = unsafe {
            (
                self.lines.get_unchecked(slot >> 2),
                *self.radius.get_unchecked(slot),
            )
        };
        let reach = radius + r;
        length2(pos - DVec2::new(line.x[slot & 3], line.y[slot & 3])) < reach * reach
    }

    /// Whether a disc of radius `radius` at `pos` overlaps any particle in the
    /// grid other than `exclude`: `|pos - p_j| < radius + r_j`.
    #[inline(always)]
    pub fn overlaps_any(&self, pos: DVec2, radius: f64, exclude: u32) -> bool {
        self.overlaps_any_at(self.layout.raw_coords(pos), pos, radius, exclude)
    }

    /// [`CellGrid::overlaps_any`] with the raw coordinates of `pos` already known.
    #[inline(always)]
    pub(crate) fn overlaps_any_at(
        &self,
        raw: (i32, i32),
        pos: DVec2,
        radius: f64,
        exclude: u32,
    ) -> bool {
        let skip = self.skipped_slot(exclude);
        // Interior cells (the common case): the 3 x 3 block is inside the grid,
        // needs no clamping, and in a periodic box no image either.
        match self.layout.interior_index(raw) {
            Some(centre) => self.block_overlaps(centre, pos, radius, skip),
            None => self.overlaps_any_edge(raw, pos, radius, skip),
        }
    }

    /// [`CellGrid::overlaps_any`] for a point of the interior cell `centre`
    /// ([`super::GridLayout::interior_index`]).
    #[inline(always)]
    pub(crate) fn overlaps_any_interior(
        &self,
        centre: usize,
        pos: DVec2,
        radius: f64,
        exclude: u32,
    ) -> bool {
        self.block_overlaps(centre, pos, radius, self.skipped_slot(exclude))
    }

    /// The slot of particle `id`, `usize::MAX` when it has none: ids are
    /// unique, so skipping its slot skips it, without reading ids in the
    /// scan.
    #[inline(always)]
    fn skipped_slot(&self, id: u32) -> usize {
        match self.home.get(id as usize) {
            Some(&slot) if slot != NONE => slot as usize,
            _ => usize::MAX,
        }
    }

    /// The 3 × 3 block around the interior cell `centre`, without the slot
    /// `skip`.
    #[inline(always)]
    fn block_overlaps(&self, centre: usize, pos: DVec2, radius: f64, skip: usize) -> bool {
        let stride = self.layout.dims().0 as usize;
        debug_assert!(centre + stride + 1 < self.count.len());
        let reach = radius + self.max_radius;
        let reach2 = reach * reach;
        #[cfg(target_arch = "x86_64")]
        if self.wide && self.capacity == 4 {
            // SAFETY: `wide` is set only where the processor has AVX;
            // the block is interior (the caller's contract).
            return unsafe { self.block_overlaps_avx(centre, stride, pos, radius, reach2, skip) };
        }
        block_order!(centre, stride, |cell| {
            self.cell_overlaps(cell, pos, radius, reach2, skip, None)
        })
    }

    /// The 3 × 3 block around the interior cell `centre` of a grid of
    /// capacity 4 (one line a cell, line index = cell index), compiled for
    /// AVX: four lanes a line in one instruction each.
    ///
    /// # Safety
    /// `centre` is interior ([`super::GridLayout::interior_index`]), so every
    /// cell of the block exists; the capacity is 4; the processor has AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn block_overlaps_avx(
        &self,
        centre: usize,
        stride: usize,
        pos: DVec2,
        radius: f64,
        reach2: f64,
        skip: usize,
    ) -> bool {
        debug_assert!(self.capacity == 4 && centre + stride + 1 < self.lines.len());
        // Every line of the block tested, no branch between them: bit
        // 4 j + k for slot k of the block's j-th line.
        let first = centre - stride - 1;
        let mut all = 0u64;
        macro_rules! scan {
            ($($j:literal: $line:expr),+) => {$(
                // SAFETY: the caller guarantees the block exists and AVX.
                let hits = unsafe { line_hits_avx(self.lines.get_unchecked($line), pos, reach2) };
                // through `opaque`: built for AVX-512, the compiler turned these
                // nine shifts into a vector fed by a chain of eight inserts,
                // and the scan ran about 20% slower than the plain shifts
                all |= crate::hint::opaque(u64::from(hits)) << (4 * $j);
            )+};
        }
        scan!(0: first, 1: first + 1, 2: first + 2,
              3: centre - 1, 4: centre, 5: centre + 1,
              6: centre + stride - 1, 7: centre + stride, 8: centre + stride + 1);
        // the moving disc's own slot always passes the shared test
        let all = all & !own_bit(first, stride, skip);
        if self.shared_test_exact(radius) {
            return all != 0;
        }
        if all == 0 {
            return false;
        }
        self.block_hits_overlap(centre, stride, all, pos, radius)
    }

    /// Whether the shared test against the largest radius was exact for a
    /// disc of `radius`: every disc in the grid, and this one, of the same.
    #[inline(always)]
    fn shared_test_exact(&self, radius: f64) -> bool {
        self.min_radius == self.max_radius && radius == self.max_radius
    }

    /// Whether one of the block's slots whose bits are set in `all` (see
    /// [`CellGrid::block_overlaps_avx`]) overlaps the disc.
    #[inline(never)]
    fn block_hits_overlap(
        &self,
        centre: usize,
        stride: usize,
        all: u64,
        pos: DVec2,
        radius: f64,
    ) -> bool {
        let rows = [centre - stride - 1, centre - 1, centre + stride - 1];
        let line = |j: usize| rows[j / 3] + j % 3;
        self.hits_overlap(all, line, pos, radius, DVec2::length_squared)
    }

    /// Whether one of the slots whose bits are set in `all` (bit 4 j + k
    /// for slot k of line `line(j)`: the shared test's candidates)
    /// overlaps the disc, each by its own radius, `length2` measuring the
    /// separation.
    #[inline(always)]
    fn hits_overlap(
        &self,
        mut all: u64,
        line: impl Fn(usize) -> usize,
        pos: DVec2,
        radius: f64,
        length2: impl Fn(DVec2) -> f64,
    ) -> bool {
        while all != 0 {
            let bit = all.trailing_zeros() as usize;
            all &= all - 1;
            let slot = (line(bit >> 2) << 2) + (bit & 3);
            if self.slot_overlaps(slot, pos, radius, &length2) {
                return true;
            }
        }
        false
    }

    /// The nine cells `cells` of a periodic grid of capacity 4 around an
    /// edge cell (wrapped across the box), without the slot `skip`, by the
    /// minimum image: every line tested with no branch between them, as
    /// [`CellGrid::block_overlaps_avx`] does inside.
    ///
    /// # Safety
    /// The cells exist; the capacity is 4; the processor has AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn edge_block_overlaps_avx(
        &self,
        cells: &[usize; 9],
        pos: DVec2,
        radius: f64,
        reach2: f64,
        skip: usize,
        per: &Periodic,
    ) -> bool {
        debug_assert!(self.capacity == 4 && cells.iter().all(|&c| c < self.lines.len()));
        let mut all = 0u64;
        for (j, &line) in cells.iter().enumerate() {
            // SAFETY: the caller guarantees the cells exist and AVX.
            let hits =
                unsafe { line_hits_image_avx(self.lines.get_unchecked(line), pos, reach2, per) };
            all |= u64::from(hits) << (4 * j);
        }
        if let Some(j) = cells.iter().position(|&line| line == skip >> 2) {
            // the moving disc's own slot always passes the shared test
            all &= !(1 << (4 * j + (skip & 3)));
        }
        if self.shared_test_exact(radius) {
            return all != 0;
        }
        self.hits_overlap(all, |j| cells[j], pos, radius, |d| per.image_squared(d))
    }

    /// Whether one of the slots of line `line` whose bits are set in `hits`
    /// (the shared test's candidates), other than slot `skip`, overlaps the
    /// disc.
    #[inline(always)]
    fn line_overlaps(
        &self,
        line: usize,
        mut hits: u32,
        pos: DVec2,
        radius: f64,
        skip: usize,
    ) -> bool {
        if line == skip >> 2 {
            // the moving disc's own slot always passes the shared test
            hits &= !(1 << (skip & 3));
        }
        self.hits_overlap(
            u64::from(hits),
            |_| line,
            pos,
            radius,
            DVec2::length_squared,
        )
    }

    /// Whether the disc overlaps a particle in `cell` other than slot
    /// `skip`: by the shared test on whole lines (`reach2`), then the exact
    /// one; or, when `per` is given, slot by slot by the minimum image.
    #[inline(always)]
    fn cell_overlaps(
        &self,
        cell: usize,
        pos: DVec2,
        radius: f64,
        reach2: f64,
        skip: usize,
        per: Option<&Periodic>,
    ) -> bool {
        if let Some(per) = per {
            // one slot at a time: a cell holds about one disc, and four
            // images a line cost more than that
            return self.cell_slots(cell).any(|s| {
                s != skip && self.slot_overlaps(s, pos, radius, |d| per.image_squared(d))
            });
        }
        let lines = if self.capacity == 4 {
            1
        } else {
            (self.count[cell] as usize).div_ceil(4)
        };
        let first = cell << (self.shift - 2);
        (first..first + lines).any(|line| {
            let hits = line_hits(&self.lines[line], pos, reach2);
            hits != 0 && self.line_overlaps(line, hits, pos, radius, skip)
        })
    }

    /// The 3 x 3 block of a cell on the edge of the grid: clamped, or wrapped
    /// around with minimum images when periodic.
    #[inline(never)]
    fn overlaps_any_edge(&self, raw: (i32, i32), pos: DVec2, radius: f64, skip: usize) -> bool {
        let reach = radius + self.max_radius;
        let reach2 = reach * reach;
        let (cx, cy) = self.layout.clamp(raw);
        let (nx, ny) = self.layout.dims();
        if let Some(per) = self.layout.periodicity() {
            let xs = neighbours(cx, nx);
            #[cfg(target_arch = "x86_64")]
            if self.wide && self.capacity == 4 {
                let ys = neighbours(cy, ny);
                let cells = std::array::from_fn(|j| (ys[j / 3] * nx + xs[j % 3]) as usize);
                // SAFETY: `wide` is set only where the processor has AVX;
                // the cells are the grid's (wrapped into it).
                return unsafe {
                    self.edge_block_overlaps_avx(&cells, pos, radius, reach2, skip, per)
                };
            }
            for iy in neighbours(cy, ny) {
                let row = (iy * nx) as usize;
                for ix in xs {
                    let cell = row + ix as usize;
                    if self.cell_overlaps(cell, pos, radius, reach2, skip, Some(per)) {
                        return true;
                    }
                }
            }
            return false;
        }
        for iy in (cy - 1).max(0)..(cy + 2).min(ny) {
            let row = (iy * nx) as usize;
            for ix in (cx - 1).max(0)..(cx + 2).min(nx) {
                if self.cell_overlaps(row + ix as usize, pos, radius, reach2, skip, None) {
                    return true;
                }
            }
        }
        false
    }

    /// Calls `f` for every particle in the 3 × 3 block of cells around `pos`
    /// (a superset of those within one cell size of it; in a periodic grid
    /// the block wraps around, and separations need [`CellGrid::image`]).
    #[inline]
    pub fn for_each_near(&self, pos: DVec2, mut f: impl FnMut(&Slot)) {
        let layout = &self.layout;
        let (cx, cy) = layout.clamp(layout.raw_coords(pos));
        let (nx, ny) = layout.dims();
        let mut visit = |ix: i32, iy: i32| {
            for s in self.cell_slots(layout.index((ix, iy))) {
                f(&self.slot(s));
            }
        };
        if layout.periodicity().is_some() {
            let xs = neighbours(cx, nx);
            for iy in neighbours(cy, ny) {
                for ix in xs {
                    visit(ix, iy);
                }
            }
            return;
        }
        for iy in (cy - 1).max(0)..(cy + 2).min(ny) {
            for ix in (cx - 1).max(0)..(cx + 2).min(nx) {
                visit(ix, iy);
            }
        }
    }

    /// Writes to `out` the ids above `after` of the particles whose discs
    /// come within `margin` of the disc of `radius` at `pos` (`|pos − p_j|
    /// < (radius + r_j) + margin`, the minimum image in a periodic grid),
    /// in no particular order, and returns how many. `out` has room for
    /// the particles of a 3 × 3 block ([`CellGrid::cell_capacity`] × 9).
    ///
    /// For neighbour lists: away from the edges the slots are tested a
    /// line of four at once, and the ids kept without a branch (a loop
    /// over a cell's particles would end on a mispredicted branch in each
    /// cell; a cell's particles fill its first lines).
    #[inline]
    pub fn ids_within(
        &self,
        pos: DVec2,
        radius: f64,
        margin: f64,
        after: usize,
        out: &mut [u32],
    ) -> usize {
        assert!(out.len() >= 9 * self.capacity, "room for a 3 x 3 block");
        let mut n = 0;
        match self.layout.interior_index(self.layout.raw_coords(pos)) {
            Some(centre) => {
                let (stride, per) = (self.layout.dims().0 as usize, self.capacity / 4);
                for row in [centre - stride, centre, centre + stride] {
                    for cell in row - 1..row + 2 {
                        // the lines holding the cell's particles, and one
                        // (empty) for an empty cell: almost always one
                        let used = 1 + (self.count[cell] as usize).saturating_sub(1) / 4;
                        for line in cell * per..cell * per + used {
                            let slots = 4 * line..4 * line + 4;
                            let radii = self.radius[slots.clone()].try_into().expect("a line");
                            let hits = line_within(&self.lines[line], radii, pos, radius, margin);
                            for (k, &id) in self.id[slots].iter().enumerate() {
                                out[n] = id;
                                n += ((hits >> k) & (id as usize > after) as u32 & 1) as usize;
                            }
                        }
                    }
                }
            }
            _ => self.for_each_near(pos, |s| {
                let reach = radius + s.radius + margin;
                let near = self.image(pos - s.pos).length_squared() < reach * reach;
                out[n] = s.id;
                n += (near && s.id as usize > after) as usize;
            }),
        }
        n
    }
}

/// The bit of slot `skip` in a block mask of [`CellGrid::block_overlaps_avx`]
/// (bit 4 j + k for slot k of the block's j-th line, rows `stride` apart
/// from the line `first`), 0 when its line is not in the block: found once
/// a block, where a test per line costs four instructions a line. A grid
/// with an interior has at least three cells a row, so a line `c < 3`
/// past a row's first is in that row.
#[cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]
#[inline(always)]
fn own_bit(first: usize, stride: usize, skip: usize) -> u64 {
    let rel = (skip >> 2).wrapping_sub(first);
    let row = usize::from(rel >= stride) + usize::from(rel >= 2 * stride);
    let col = rel.wrapping_sub(row * stride);
    if col < 3 {
        1 << (4 * (3 * row + col) + (skip & 3))
    } else {
        0
    }
}

#[cfg(test)]
mod tests {
    use super::super::GridLayout;
    use super::*;
    use crate::geometry::Aabb;

    fn grid() -> CellGrid {
        let area = Aabb::new(DVec2::new(-5.0, -5.0), DVec2::new(5.0, 5.0));
        CellGrid::new(GridLayout::new(area, 1.0), 64)
    }

    fn periodic(area: Aabb, n: usize) -> CellGrid {
        CellGrid::new(GridLayout::periodic(area, 1.0).unwrap(), n)
    }

    #[test]
    fn own_bit_marks_the_slot_where_its_line_is_in_the_block() {
        for stride in [3usize, 4, 7] {
            let centre = 2 * stride + 2;
            let first = centre - stride - 1;
            let block: Vec<usize> = (0..3)
                .flat_map(|row| (0..3).map(move |col| first + row * stride + col))
                .collect();
            for line in 0..6 * stride + 6 {
                for k in 0..4 {
                    let want = block
                        .iter()
                        .position(|&l| l == line)
                        .map_or(0, |j| 1u64 << (4 * j + k));
                    assert_eq!(
                        own_bit(first, stride, 4 * line + k),
                        want,
                        "{stride} {line} {k}"
                    );
                }
            }
            assert_eq!(own_bit(first, stride, usize::MAX), 0);
        }
    }

    #[test]
    fn overlap_query_matches_brute_force() {
        let mut g = grid();
        let mut rng = crate::rng::stream(5, 0);
        let mut pts = Vec::new();
        for id in 0..64 {
            let p = DVec2::new(
                crate::rng::uniform_in(&mut rng, -7.0, 7.0),
                crate::rng::uniform_in(&mut rng, -7.0, 7.0),
            );
            g.insert(id, p, 0.5);
            pts.push(p);
        }
        for _ in 0..2000 {
            let q = DVec2::new(
                crate::rng::uniform_in(&mut rng, -8.0, 8.0),
                crate::rng::uniform_in(&mut rng, -8.0, 8.0),
            );
            let brute = pts
                .iter()
                .enumerate()
                .any(|(i, p)| i != 3 && (q - *p).length() < 1.0);
            assert_eq!(g.overlaps_any(q, 0.5, 3), brute, "at {q}");
        }
    }

    #[test]
    fn periodic_queries_see_across_the_edges() {
        let area = Aabb::new(DVec2::new(0.0, 0.0), DVec2::new(10.0, 10.0));
        let mut g = periodic(area, 4);
        g.insert(0, DVec2::new(0.2, 5.0), 0.5);
        g.insert(1, DVec2::new(5.0, 9.9), 0.5);
        assert!(g.overlaps_any(DVec2::new(9.5, 5.0), 0.5, 99), "across x");
        assert!(g.overlaps_any(DVec2::new(5.0, 0.3), 0.5, 99), "across y");
        assert!(!g.overlaps_any(DVec2::new(8.9, 5.0), 0.5, 99));
        assert!(
            g.overlaps_any(DVec2::new(10.3, 5.0), 0.5, 99),
            "a point outside the box wraps"
        );
    }

    #[test]
    fn periodic_queries_agree_with_a_brute_force_minimum_image_scan() {
        // discs near every edge and corner, probes inside and just outside
        let area = Aabb::new(DVec2::new(-3.0, 1.0), DVec2::new(4.5, 8.5));
        let n = 60;
        let mut g = periodic(area, n);
        let per = *g.layout().periodicity().unwrap();
        let mut rng = crate::rng::stream(11, 0);
        let mut u = || crate::rng::uniform(&mut rng);
        let mut pos = Vec::new();
        for i in 0..n {
            let p = DVec2::new(-3.0 + 7.5 * u(), 1.0 + 7.5 * u());
            g.insert(i, p, 0.5);
            pos.push(p);
        }
        for k in 0..200_000u32 {
            let q = DVec2::new(-3.1 + 7.7 * u(), 0.9 + 7.7 * u());
            let exclude = k % 70;
            let brute = pos
                .iter()
                .enumerate()
                .any(|(i, p)| i as u32 != exclude && per.image(q - *p).length() < 1.0);
            assert_eq!(g.overlaps_any(q, 0.5, exclude), brute, "at {q}");
        }
    }

    /// Discs of mixed radii, sparse (one line a cell) and crowded (cells
    /// grown to 8, 16 slots): every query against a brute-force scan, with
    /// and without a periodic box, with and without the AVX scan, for
    /// present and absent excluded ids.
    #[test]
    fn mixed_radii_and_full_cells_agree_with_a_brute_force_scan() {
        let area = Aabb::new(DVec2::new(0.0, 0.0), DVec2::new(8.0, 8.0));
        let cases = [false, true].into_iter().flat_map(|periodic| {
            [false, true]
                .into_iter()
                .flat_map(move |wide| [(periodic, wide, false), (periodic, wide, true)])
        });
        for (is_periodic, wide, crowd) in cases {
            let n = if crowd { 400 } else { 60 };
            let mut g = if is_periodic {
                periodic(area, n)
            } else {
                CellGrid::new(GridLayout::new(area, 1.0), n)
            };
            g.set_wide(wide);
            let mut rng = crate::rng::stream(17, is_periodic as u64 + 2 * crowd as u64);
            let mut u = || crate::rng::uniform(&mut rng);
            let mut discs = Vec::new();
            for i in 0..n {
                // a crowd in one corner overflows its cells
                let p = if crowd && i % 3 == 0 {
                    DVec2::new(1.0 + 1.5 * u(), 1.0 + 1.5 * u())
                } else {
                    DVec2::new(8.0 * u(), 8.0 * u())
                };
                let r = 0.05 + 0.45 * u();
                g.insert(i, p, r);
                discs.push((p, r));
            }
            // the crowd grows the cells past one line; without it they keep
            // one line each, the case the AVX and SSE2 block scans handle
            assert_eq!(g.capacity > 4, crowd);
            // move some and remove some, so slots are reshuffled
            for i in (0..n).step_by(7) {
                let p = DVec2::new(8.0 * u(), 8.0 * u());
                g.relocate(i, p);
                discs[i].0 = p;
            }
            for i in (3..n).step_by(11) {
                g.remove(i);
                discs[i].1 = f64::NAN;
            }
            for k in 0..20_000 {
                let q = DVec2::new(-0.5 + 9.0 * u(), -0.5 + 9.0 * u());
                let r = 0.05 + 0.45 * u();
                let exclude = (k * 13 % (n + 20)) as u32;
                let brute = discs.iter().enumerate().any(|(i, &(p, rj))| {
                    let reach = r + rj;
                    i as u32 != exclude && g.image(q - p).length_squared() < reach * reach
                });
                assert_eq!(
                    g.overlaps_any(q, r, exclude),
                    brute,
                    "at {q}, r {r}, periodic {is_periodic}"
                );
                // the neighbour-list query: reach (r + r_j) + margin within
                // one cell
                let (r, margin, after) = (0.7 * r, 0.15 * u(), k % (n + 5));
                let mut want: Vec<u32> = (after + 1..n)
                    .filter(|&i| {
                        let (p, rj) = discs[i];
                        let reach = r + rj + margin;
                        g.image(q - p).length_squared() < reach * reach
                    })
                    .map(|i| i as u32)
                    .collect();
                let mut out = vec![0; 9 * g.capacity];
                let found = g.ids_within(q, r, margin, after, &mut out);
                let mut got = out[..found].to_vec();
                got.sort_unstable();
                want.sort_unstable();
                assert_eq!(got, want, "at {q}, periodic {is_periodic}, crowd {crowd}");
            }
        }
    }
}
