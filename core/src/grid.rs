//! A uniform cell grid for neighbour queries.
//!
//! Cells are squares of side at least the largest interaction range, so every
//! disc that can touch a point lies in the 3 × 3 block of cells around it.
//! Each cell holds up to `capacity` slots. Their centres are stored apart
//! from everything else, four to a 64-byte line ([`Line`]: four x, then four
//! y), so the overlap scan reads one cache line per cell and tests four slots
//! with a few SSE2 instructions, without a branch per slot. The scan first
//! compares against the largest radius in the grid, which is exact for equal
//! discs and a superset otherwise; only a hit looks up the slot's own radius.
//! When a cell overflows (soft discs squeezed together, a user's exotic state)
//! the grid rebuilds itself with twice the capacity: rare, and never a
//! failure.
//!
//! Points outside the grid's area are clamped into the border cells. Clamping
//! never separates two points that are closer than one cell, so queries stay
//! exact; the border cells just get busier.
//!
//! A periodic grid ([`CellGrid::periodic`]) tiles its box exactly, wraps the
//! neighbour cells around the edges and measures distances by the minimum
//! image.

use glam::DVec2;

use crate::geometry::Aabb;

const NONE: u32 = u32::MAX;

/// The centres of four consecutive slots of one cell. An unused slot has its
/// centre at infinity, which fails every distance test, so a scan reads
/// whole lines.
#[derive(Debug, Clone, Copy)]
#[repr(C, align(64))]
struct Line {
    x: [f64; 4],
    y: [f64; 4],
}

const EMPTY_LINE: Line = Line {
    x: [f64::INFINITY; 4],
    y: [f64::INFINITY; 4],
};

/// Which of the four centres of `line` lie closer to `pos` than
/// `sqrt(reach2)`: bit `k` for slot `k`. Each squared distance is
/// `(pos - c).x² + (pos - c).y²`, the same operations in the same order as
/// [`DVec2::length_squared`] of the separation, so equal bit for bit.
#[inline(always)]
fn line_hits(line: &Line, pos: DVec2, reach2: f64) -> u32 {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of every x86-64 target; `Line` is 64-byte
        // aligned, so each pair of lanes is 16-byte aligned.
        unsafe {
            let (px, py, r2) = (_mm_set1_pd(pos.x), _mm_set1_pd(pos.y), _mm_set1_pd(reach2));
            let dx01 = _mm_sub_pd(px, _mm_load_pd(line.x.as_ptr()));
            let dx23 = _mm_sub_pd(px, _mm_load_pd(line.x.as_ptr().add(2)));
            let dy01 = _mm_sub_pd(py, _mm_load_pd(line.y.as_ptr()));
            let dy23 = _mm_sub_pd(py, _mm_load_pd(line.y.as_ptr().add(2)));
            let d01 = _mm_add_pd(_mm_mul_pd(dx01, dx01), _mm_mul_pd(dy01, dy01));
            let d23 = _mm_add_pd(_mm_mul_pd(dx23, dx23), _mm_mul_pd(dy23, dy23));
            let lo = _mm_movemask_pd(_mm_cmplt_pd(d01, r2)) as u32;
            let hi = _mm_movemask_pd(_mm_cmplt_pd(d23, r2)) as u32;
            lo | hi << 2
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        line_hits_scalar(line, pos, reach2)
    }
}

/// [`line_hits`] one slot at a time: the portable version, and the
/// reference the SIMD ones are tested against.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
fn line_hits_scalar(line: &Line, pos: DVec2, reach2: f64) -> u32 {
    let mut hits = 0;
    for k in 0..4 {
        let d = pos - DVec2::new(line.x[k], line.y[k]);
        hits |= ((d.length_squared() < reach2) as u32) << k;
    }
    hits
}

/// [`line_hits`] with 256-bit AVX operations: the same operations per lane,
/// so the same answers bit for bit.
///
/// # Safety
/// The processor has AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn line_hits_avx(line: &Line, pos: DVec2, reach2: f64) -> u32 {
    use std::arch::x86_64::*;
    // SAFETY: `Line` is 64-byte aligned, so both halves are 32-byte aligned.
    unsafe {
        let dx = _mm256_sub_pd(_mm256_set1_pd(pos.x), _mm256_load_pd(line.x.as_ptr()));
        let dy = _mm256_sub_pd(_mm256_set1_pd(pos.y), _mm256_load_pd(line.y.as_ptr()));
        let d2 = _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy));
        _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(d2, _mm256_set1_pd(reach2))) as u32
    }
}

/// `$test` for each cell of the 3 × 3 block around `$centre` (rows
/// `$stride` apart) until one is true: the centre row first, where the
/// nearest neighbours most likely are. The test is pasted in, once per cell.
macro_rules! block_order {
    ($centre:expr, $stride:expr, |$cell:ident| $test:expr) => {{
        let (centre, stride): (usize, usize) = ($centre, $stride);
        let (up, down) = (centre - stride, centre + stride);
        #[rustfmt::skip]
        let hit = ({ let $cell = centre; $test })
            || ({ let $cell = centre - 1; $test })
            || ({ let $cell = centre + 1; $test })
            || ({ let $cell = up; $test })
            || ({ let $cell = up - 1; $test })
            || ({ let $cell = up + 1; $test })
            || ({ let $cell = down; $test })
            || ({ let $cell = down - 1; $test })
                    || ({ let $cell = down + 1; $test });
        hit
    }};
}

/// `i` wrapped into `0..n` (no integer division: the hot path calls this a
/// dozen times per query). Exact for `-n <= i < 2n`, else falls back.
#[inline(always)]
fn wrap_index(i: i32, n: i32) -> i32 {
    if i < 0 {
        if i >= -n { i + n } else { i.rem_euclid(n) }
    } else if i >= n {
        if i < 2 * n { i - n } else { i.rem_euclid(n) }
    } else {
        i
    }
}

/// The three cells `c - 1, c, c + 1` of a periodic row (`0 <= c < n`, `n >= 3`).
#[inline(always)]
fn neighbours(c: i32, n: i32) -> [i32; 3] {
    [
        if c == 0 { n - 1 } else { c - 1 },
        c,
        if c == n - 1 { 0 } else { c + 1 },
    ]
}

/// `x.floor() as i32` without the libm call that baseline x86-64 (no
/// SSE4.1 `roundsd`) makes for `floor`; saturates like `as`.
#[inline(always)]
fn fast_floor(x: f64) -> i32 {
    let t = x as i32;
    t.saturating_sub((x < t as f64) as i32)
}

/// `(q.x.floor() as i32, q.y.floor() as i32)`, both at once with SSE2 where
/// that is exact (every value truncates in range); [`fast_floor`] otherwise.
#[inline(always)]
fn floor2(q: DVec2) -> (i32, i32) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::*;
        // SAFETY: SSE2 is part of every x86-64 target.
        let (t, f) = unsafe {
            let v = _mm_set_pd(q.y, q.x);
            let t = _mm_cvttpd_epi32(v);
            // -1 in the lanes that truncated upwards (negative, not whole)
            let up = _mm_castpd_si128(_mm_cmplt_pd(v, _mm_cvtepi32_pd(t)));
            let f = _mm_add_epi32(t, _mm_shuffle_epi32::<0b10_00_10_00>(up));
            let lanes = |x: __m128i| {
                (
                    _mm_cvtsi128_si32(x),
                    _mm_cvtsi128_si32(_mm_shuffle_epi32::<1>(x)),
                )
            };
            (lanes(t), lanes(f))
        };
        // truncation answers i32::MIN for NaN and out-of-range input
        if t.0 != i32::MIN && t.1 != i32::MIN {
            return f;
        }
    }
    (fast_floor(q.x), fast_floor(q.y))
}

/// Whether the processor this runs on has AVX (detected once by `std`).
fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// One particle's entry in the grid, as the queries hand it out.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Slot {
    /// Centre.
    pub pos: DVec2,
    /// Radius.
    pub radius: f64,
    /// Particle id.
    pub id: u32,
}

/// The lengths of a periodic box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodic {
    /// Box size.
    pub size: DVec2,
    half: DVec2,
}

impl Periodic {
    /// The minimum image of a separation shorter than 1.5 box lengths.
    #[inline(always)]
    pub fn image(&self, mut d: DVec2) -> DVec2 {
        // branches, not `round`: baseline x86-64 has no rounding instruction
        if d.x > self.half.x {
            d.x -= self.size.x;
        } else if d.x < -self.half.x {
            d.x += self.size.x;
        }
        if d.y > self.half.y {
            d.y -= self.size.y;
        } else if d.y < -self.half.y {
            d.y += self.size.y;
        }
        d
    }

    /// [`Periodic::image`] without branches (the separations to neighbours
    /// across an edge fall either side of half a box at random):
    /// `(d - size) + 0`, `(d - 0) + size` or `(d - 0) + 0`. Equal to it
    /// except that -0 may come out as +0, so the squared length is the same
    /// bit for bit; for overlap tests only.
    #[inline(always)]
    fn image_squared(&self, d: DVec2) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::x86_64::*;
            // SAFETY: SSE2 is part of every x86-64 target.
            unsafe {
                let v = _mm_set_pd(d.y, d.x);
                let size = _mm_set_pd(self.size.y, self.size.x);
                let half = _mm_set_pd(self.half.y, self.half.x);
                let sub = _mm_and_pd(_mm_cmpgt_pd(v, half), size);
                let add = _mm_and_pd(_mm_cmplt_pd(v, _mm_sub_pd(_mm_setzero_pd(), half)), size);
                let v = _mm_add_pd(_mm_sub_pd(v, sub), add);
                let sq = _mm_mul_pd(v, v);
                _mm_cvtsd_f64(_mm_add_sd(sq, _mm_unpackhi_pd(sq, sq)))
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self.image(d).length_squared()
        }
    }
}

/// The grid. Owned by a [`crate::World`], kept in step with its particles.
#[derive(Debug, Clone)]
pub struct CellGrid {
    origin: DVec2,
    cell: DVec2,
    inv_cell: DVec2,
    periodic: Option<Periodic>,
    nx: i32,
    ny: i32,
    /// Interior cells along x and y, `n - 2` (0 for a grid narrower than 3
    /// cells): raw coordinates `i` are interior when `i - 1 < n - 2`, unsigned.
    inner: (u32, u32),
    capacity: usize,
    /// `log2(capacity)`: the capacity is a power of two, so slot → cell is a
    /// shift, not a division (the hot loop does it on every accepted move).
    shift: u32,
    /// Occupied slots of each cell: they come first in the cell.
    count: Vec<u32>,
    /// Slot centres, `capacity / 4` lines a cell.
    lines: Vec<Line>,
    /// Slot radii and particle ids (`NONE` when unused).
    radius: Vec<f64>,
    id: Vec<u32>,
    /// The slot of each particle, `NONE` when it is not in the grid.
    home: Vec<u32>,
    /// No radius in the grid is larger: the scan's first, shared test.
    max_radius: f64,
    /// Whether the processor has AVX: interior scans then take four lanes
    /// at once (same results).
    wide: bool,
}

/// The most cells a grid has (about a million: 116 MiB of slots, room for
/// a million dense discs). A larger area gets larger cells: slower
/// neighbour scans, same results.
pub const MAX_CELLS: i64 = 1 << 20;

/// Shrinks an `nx` × `ny` layout to at most [`MAX_CELLS`] cells, keeping
/// its aspect.
fn limit_cells(nx: i32, ny: i32) -> (i32, i32) {
    let cells = nx as i64 * ny as i64;
    if cells <= MAX_CELLS {
        return (nx, ny);
    }
    let f = (MAX_CELLS as f64 / cells as f64).sqrt();
    let nx = ((nx as f64 * f).floor() as i32).max(1);
    let ny = ((MAX_CELLS / nx as i64) as i32).clamp(1, ny);
    (nx, ny)
}

impl CellGrid {
    /// A grid over `area` with cells of side at least `cell`, for `n` particles.
    pub fn new(area: Aabb, cell: f64, n: usize) -> Self {
        Self::new_sized(area, cell, n, true)
    }

    fn new_sized(area: Aabb, cell: f64, n: usize, alloc: bool) -> Self {
        assert!(cell > 0.0 && cell.is_finite(), "cell size must be positive");
        let size = area.size();
        let nx = ((size.x / cell).floor() as i32).clamp(1, 1 << 14);
        let ny = ((size.y / cell).floor() as i32).clamp(1, 1 << 14);
        let (nx, ny) = limit_cells(nx, ny);
        // stretch the cells to tile the area exactly (never below `cell`)
        let cell = (size.x / nx as f64).max(size.y / ny as f64).max(cell);
        Self::with_layout(area.min, DVec2::splat(cell), None, (nx, ny), n, alloc)
    }

    /// The layout [`CellGrid::new`] would have (dims, cell sizes), without
    /// allocating its cells: for compiling a scene's cell lists.
    pub fn layout(area: Aabb, cell: f64) -> Self {
        Self::new_sized(area, cell, 0, false)
    }

    /// The layout of [`CellGrid::periodic`], without allocating its cells.
    pub fn periodic_layout(area: Aabb, cell: f64) -> Result<Self, String> {
        Self::periodic_sized(area, cell, 0, false)
    }

    /// A periodic grid over the box `area`: cells of sides at least `cell`
    /// that tile it exactly, at least three along each side (else a disc
    /// would meet its own images); `Err` says why not.
    pub fn periodic(area: Aabb, cell: f64, n: usize) -> Result<Self, String> {
        Self::periodic_sized(area, cell, n, true)
    }

    fn periodic_sized(area: Aabb, cell: f64, n: usize, alloc: bool) -> Result<Self, String> {
        let size = area.size();
        let nx = (size.x / cell).floor() as i32;
        let ny = (size.y / cell).floor() as i32;
        if nx < 3 || ny < 3 {
            return Err(format!(
                "a periodic box of {} x {} is too small: it must be at least 3 x {cell} on each side",
                size.x, size.y
            ));
        }
        let (nx, ny) = limit_cells(nx.min(1 << 14), ny.min(1 << 14));
        let (nx, ny) = (nx.max(3), ny.max(3));
        let cell = DVec2::new(size.x / nx as f64, size.y / ny as f64);
        let periodic = Some(Periodic {
            size,
            half: 0.5 * size,
        });
        Ok(Self::with_layout(
            area.min,
            cell,
            periodic,
            (nx, ny),
            n,
            alloc,
        ))
    }

    fn with_layout(
        origin: DVec2,
        cell: DVec2,
        periodic: Option<Periodic>,
        (nx, ny): (i32, i32),
        n: usize,
        alloc: bool,
    ) -> Self {
        let capacity = 4;
        let cells = if alloc { (nx * ny) as usize } else { 0 };
        Self {
            origin,
            cell,
            inv_cell: DVec2::ONE / cell,
            periodic,
            nx,
            ny,
            inner: ((nx - 2).max(0) as u32, (ny - 2).max(0) as u32),
            capacity,
            shift: capacity.trailing_zeros(),
            count: vec![0; cells],
            lines: vec![EMPTY_LINE; cells * capacity / 4],
            radius: vec![0.0; cells * capacity],
            id: vec![NONE; cells * capacity],
            home: vec![NONE; n],
            max_radius: 0.0,
            wide: has_avx(),
        }
    }

    /// Turns the AVX scan off (or back on, where the processor has AVX), so
    /// that tests can compare the two paths on one machine.
    #[cfg(test)]
    fn set_wide(&mut self, on: bool) {
        self.wide = on && has_avx();
    }

    /// Shortest side of a cell.
    pub fn cell_size(&self) -> f64 {
        self.cell.x.min(self.cell.y)
    }

    /// The periodic box, if the grid is periodic.
    pub fn periodicity(&self) -> Option<&Periodic> {
        self.periodic.as_ref()
    }

    /// The separation `d` as the grid measures it: the minimum image in a
    /// periodic box, `d` itself otherwise.
    #[inline(always)]
    pub fn image(&self, d: DVec2) -> DVec2 {
        match &self.periodic {
            Some(p) => p.image(d),
            None => d,
        }
    }

    /// Number of cells along x and y.
    pub fn dims(&self) -> (i32, i32) {
        (self.nx, self.ny)
    }

    /// The area of cell `(ix, iy)`.
    pub fn cell_area(&self, ix: i32, iy: i32) -> Aabb {
        let min = self.origin + DVec2::new(ix as f64, iy as f64) * self.cell;
        Aabb {
            min,
            max: min + self.cell,
        }
    }

    /// Unclamped cell coordinates of `p`.
    #[inline(always)]
    pub fn raw_coords(&self, p: DVec2) -> (i32, i32) {
        floor2((p - self.origin) * self.inv_cell)
    }

    /// Whether raw coordinates fall inside the grid.
    #[inline(always)]
    pub fn in_grid(&self, (ix, iy): (i32, i32)) -> bool {
        (ix as u32) < self.nx as u32 && (iy as u32) < self.ny as u32
    }

    /// Coordinates clamped into the grid (wrapped around, when periodic).
    #[inline(always)]
    pub fn clamp(&self, (ix, iy): (i32, i32)) -> (i32, i32) {
        if self.periodic.is_some() {
            (wrap_index(ix, self.nx), wrap_index(iy, self.ny))
        } else {
            (ix.clamp(0, self.nx - 1), iy.clamp(0, self.ny - 1))
        }
    }

    /// The index of a cell whose 3 × 3 block lies inside the grid (no
    /// clamping, no wrapping), given its raw coordinates; `None` on the edge
    /// or outside.
    #[inline(always)]
    pub fn interior_index(&self, (ix, iy): (i32, i32)) -> Option<usize> {
        (((ix - 1) as u32) < self.inner.0 && ((iy - 1) as u32) < self.inner.1)
            .then(|| (iy * self.nx + ix) as usize)
    }

    /// Linear index of (clamped) cell coordinates.
    #[inline(always)]
    pub fn index(&self, (ix, iy): (i32, i32)) -> usize {
        (iy * self.nx + ix) as usize
    }

    /// Heap memory of the grid.
    pub fn heap_bytes(&self) -> usize {
        self.count.capacity() * 4
            + self.lines.capacity() * std::mem::size_of::<Line>()
            + self.radius.capacity() * 8
            + self.id.capacity() * 4
            + self.home.capacity() * 4
    }

    /// The centre of slot `slot`.
    #[inline(always)]
    fn centre(&self, slot: usize) -> DVec2 {
        let line = &self.lines[slot >> 2];
        DVec2::new(line.x[slot & 3], line.y[slot & 3])
    }

    #[inline(always)]
    fn set_centre(&mut self, slot: usize, pos: DVec2) {
        let line = &mut self.lines[slot >> 2];
        line.x[slot & 3] = pos.x;
        line.y[slot & 3] = pos.y;
    }

    /// The entry in slot `slot`.
    #[inline(always)]
    fn slot(&self, slot: usize) -> Slot {
        Slot {
            pos: self.centre(slot),
            radius: self.radius[slot],
            id: self.id[slot],
        }
    }

    /// Whether particle `id` is in the grid.
    pub fn contains(&self, id: usize) -> bool {
        self.home[id] != NONE
    }

    /// The entry of particle `id`, if it is in the grid.
    pub fn slot_of(&self, id: usize) -> Option<Slot> {
        let slot = *self.home.get(id)?;
        (slot != NONE).then(|| self.slot(slot as usize))
    }

    /// Number of particles in the grid.
    pub fn len(&self) -> usize {
        self.count.iter().map(|c| *c as usize).sum()
    }

    /// Whether the grid holds no particle.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Adds particle `id` (not yet in the grid).
    pub fn insert(&mut self, id: usize, pos: DVec2, radius: f64) {
        debug_assert_eq!(self.home[id], NONE, "particle {id} inserted twice");
        let cell = self.index(self.clamp(self.raw_coords(pos)));
        if self.count[cell] as usize == self.capacity {
            self.grow();
        }
        let slot = (cell << self.shift) + self.count[cell] as usize;
        self.set_centre(slot, pos);
        self.radius[slot] = radius;
        self.id[slot] = id as u32;
        // a NaN radius makes the shared test pass everything (not nothing)
        let radius = if radius.is_nan() {
            f64::INFINITY
        } else {
            radius
        };
        self.max_radius = self.max_radius.max(radius);
        self.count[cell] += 1;
        self.home[id] = slot as u32;
    }

    /// Takes particle `id` out of the grid (it must be in it).
    pub fn remove(&mut self, id: usize) {
        let slot = self.home[id] as usize;
        debug_assert_ne!(slot, NONE as usize, "particle {id} not in the grid");
        let cell = slot >> self.shift;
        let last = (cell << self.shift) + self.count[cell] as usize - 1;
        if slot != last {
            let moved = self.slot(last);
            self.set_centre(slot, moved.pos);
            self.radius[slot] = moved.radius;
            self.id[slot] = moved.id;
            self.home[moved.id as usize] = slot as u32;
        }
        self.set_centre(last, DVec2::INFINITY);
        self.radius[last] = 0.0;
        self.id[last] = NONE;
        self.count[cell] -= 1;
        self.home[id] = NONE;
    }

    /// Moves particle `id` (in the grid) to `pos`.
    #[inline(always)]
    pub fn relocate(&mut self, id: usize, pos: DVec2) {
        self.relocate_to_cell(id, pos, self.index(self.clamp(self.raw_coords(pos))));
    }

    /// [`CellGrid::relocate`] given the index of the cell `pos` falls in.
    #[inline(always)]
    pub fn relocate_to_cell(&mut self, id: usize, pos: DVec2, cell: usize) {
        debug_assert_eq!(cell, self.index(self.clamp(self.raw_coords(pos))));
        let slot = self.home[id] as usize;
        if slot >> self.shift == cell {
            self.set_centre(slot, pos);
        } else {
            let radius = self.radius[slot];
            self.remove(id);
            self.insert(id, pos, radius);
        }
    }

    /// Empties the grid.
    pub fn clear(&mut self) {
        self.count.fill(0);
        self.lines.fill(EMPTY_LINE);
        self.radius.fill(0.0);
        self.id.fill(NONE);
        self.home.fill(NONE);
        self.max_radius = 0.0;
    }

    fn grow(&mut self) {
        let entries: Vec<Slot> = (0..self.id.len())
            .filter(|&s| self.id[s] != NONE)
            .map(|s| self.slot(s))
            .collect();
        self.capacity *= 2;
        self.shift += 1;
        let slots = self.count.len() * self.capacity;
        self.count.fill(0);
        self.lines = vec![EMPTY_LINE; slots / 4];
        self.radius = vec![0.0; slots];
        self.id = vec![NONE; slots];
        self.home.fill(NONE);
        for s in entries {
            self.insert(s.id as usize, s.pos, s.radius);
        }
    }

    /// The occupied slots of one cell.
    #[inline(always)]
    fn cell_slots(&self, cell: usize) -> std::ops::Range<usize> {
        let start = cell << self.shift;
        start..start + self.count[cell] as usize
    }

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
        self.overlaps_any_at(self.raw_coords(pos), pos, radius, exclude)
    }

    /// [`CellGrid::overlaps_any`] with the raw coordinates of `pos` already known.
    #[inline(always)]
    pub fn overlaps_any_at(&self, raw: (i32, i32), pos: DVec2, radius: f64, exclude: u32) -> bool {
        // the excluded particle's slot: ids are unique, so skipping its slot
        // skips it, without reading ids in the scan
        let skip = match self.home.get(exclude as usize) {
            Some(&slot) if slot != NONE => slot as usize,
            _ => usize::MAX,
        };
        // Interior cells (the common case): the 3 x 3 block is inside the grid,
        // needs no clamping, and in a periodic box no image either.
        if let Some(centre) = self.interior_index(raw) {
            let stride = self.nx as usize;
            debug_assert!(centre + stride + 1 < self.count.len());
            let reach = radius + self.max_radius;
            let reach2 = reach * reach;
            #[cfg(target_arch = "x86_64")]
            if self.wide && self.capacity == 4 {
                // SAFETY: `wide` is set only where the processor has AVX;
                // the block is interior (checked above).
                return unsafe {
                    self.block_overlaps_avx(centre, stride, pos, radius, reach2, skip)
                };
            }
            return block_order!(centre, stride, |cell| {
                self.cell_overlaps(cell, pos, radius, reach2, skip, None)
            });
        }
        self.overlaps_any_edge(raw, pos, radius, skip)
    }

    /// The 3 × 3 block around the interior cell `centre` of a grid of
    /// capacity 4 (one line a cell, line index = cell index), compiled for
    /// AVX: four lanes a line in one instruction each. (The cell test is
    /// pasted in by `block_order!`, not passed as a closure: a closure is a
    /// function of its own, without AVX, into which nothing AVX inlines.)
    ///
    /// # Safety
    /// `centre` is interior ([`CellGrid::interior_index`]), so every cell of
    /// the block exists; the capacity is 4; the processor has AVX.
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
        block_order!(centre, stride, |cell| {
            // SAFETY: the caller guarantees the block exists and AVX.
            let hits = unsafe { line_hits_avx(self.lines.get_unchecked(cell), pos, reach2) };
            hits != 0 && self.line_overlaps(cell, hits, pos, radius, skip)
        })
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
        while hits != 0 {
            let slot = (line << 2) + hits.trailing_zeros() as usize;
            hits &= hits - 1;
            if self.slot_overlaps(slot, pos, radius, DVec2::length_squared) {
                return true;
            }
        }
        false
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
        let (cx, cy) = self.clamp(raw);
        if let Some(per) = &self.periodic {
            let xs = neighbours(cx, self.nx);
            for iy in neighbours(cy, self.ny) {
                let row = (iy * self.nx) as usize;
                for ix in xs {
                    let cell = row + ix as usize;
                    if self.cell_overlaps(cell, pos, radius, reach2, skip, Some(per)) {
                        return true;
                    }
                }
            }
            return false;
        }
        let x0 = (cx - 1).max(0);
        let x1 = (cx + 1).min(self.nx - 1);
        let y0 = (cy - 1).max(0);
        let y1 = (cy + 1).min(self.ny - 1);
        for iy in y0..y1 + 1 {
            let row = (iy * self.nx) as usize;
            for ix in x0..x1 + 1 {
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
        let (cx, cy) = self.clamp(self.raw_coords(pos));
        let mut visit = |ix: i32, iy: i32| {
            for s in self.cell_slots(self.index((ix, iy))) {
                f(&self.slot(s));
            }
        };
        if self.periodic.is_some() {
            let xs = neighbours(cx, self.nx);
            for iy in neighbours(cy, self.ny) {
                for ix in xs {
                    visit(ix, iy);
                }
            }
            return;
        }
        for iy in (cy - 1).max(0)..(cy + 2).min(self.ny) {
            for ix in (cx - 1).max(0)..(cx + 2).min(self.nx) {
                visit(ix, iy);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> CellGrid {
        CellGrid::new(
            Aabb::new(DVec2::new(-5.0, -5.0), DVec2::new(5.0, 5.0)),
            1.0,
            64,
        )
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
        let mut g = CellGrid::periodic(area, 1.0, 4).unwrap();
        g.insert(0, DVec2::new(0.2, 5.0), 0.5);
        g.insert(1, DVec2::new(5.0, 9.9), 0.5);
        assert!(g.overlaps_any(DVec2::new(9.5, 5.0), 0.5, 99), "across x");
        assert!(g.overlaps_any(DVec2::new(5.0, 0.3), 0.5, 99), "across y");
        assert!(!g.overlaps_any(DVec2::new(8.9, 5.0), 0.5, 99));
        assert!(
            g.overlaps_any(DVec2::new(10.3, 5.0), 0.5, 99),
            "a point outside the box wraps"
        );
        assert!((g.image(DVec2::new(9.3, -9.0)) - DVec2::new(-0.7, 1.0)).length() < 1e-12);
        assert!(CellGrid::periodic(area, 4.0, 1).is_err());
    }

    #[test]
    fn periodic_queries_agree_with_a_brute_force_minimum_image_scan() {
        // discs near every edge and corner, probes inside and just outside
        let area = Aabb::new(DVec2::new(-3.0, 1.0), DVec2::new(4.5, 8.5));
        let n = 60;
        let mut g = CellGrid::periodic(area, 1.0, n).unwrap();
        let per = *g.periodicity().unwrap();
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

    #[test]
    fn fast_floor_matches_floor() {
        for x in [
            -2.5,
            -2.0,
            -1.0,
            -0.5,
            -0.0,
            0.0,
            0.3,
            1.0,
            1.999,
            7.5,
            1e12,
            -1e12,
            f64::NAN,
        ] {
            assert_eq!(fast_floor(x), x.floor() as i32, "{x}");
        }
    }

    /// The SSE2 and AVX line tests against the scalar one, on centres close
    /// to the threshold (where a different rounding would show), unused
    /// slots, NaN and huge values.
    #[test]
    fn simd_line_tests_equal_the_scalar_one() {
        let mut rng = crate::rng::stream(23, 0);
        let mut u = || crate::rng::uniform(&mut rng);
        let specials = [f64::INFINITY, f64::NAN, 1e300, -1e300, 0.0];
        for k in 0..200_000 {
            let pos = DVec2::new(10.0 * u() - 5.0, 10.0 * u() - 5.0);
            let reach = 0.1 + u();
            let mut line = EMPTY_LINE;
            for lane in 0..4 {
                // mostly at a distance within a few ulps of `reach`
                let angle = std::f64::consts::TAU * u();
                let r = reach * (1.0 + (u() - 0.5) * 1e-15);
                line.x[lane] = pos.x + r * angle.cos();
                line.y[lane] = pos.y + r * angle.sin();
                if k % 7 == lane {
                    line.x[lane] = specials[k % specials.len()];
                }
            }
            let want = line_hits_scalar(&line, pos, reach * reach);
            assert_eq!(
                line_hits(&line, pos, reach * reach),
                want,
                "{line:?} at {pos}"
            );
            #[cfg(target_arch = "x86_64")]
            if has_avx() {
                // SAFETY: AVX was detected.
                let avx = unsafe { line_hits_avx(&line, pos, reach * reach) };
                assert_eq!(avx, want, "{line:?} at {pos}");
            }
        }
    }

    #[test]
    fn floor2_matches_floor_in_both_lanes() {
        let xs = [
            -2.5,
            -2.0,
            -0.5,
            -0.0,
            0.3,
            1.999,
            2147483647.5,
            -2147483648.0,
            -2147483648.5,
            1e12,
            -1e12,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &x in &xs {
            for &y in &xs {
                let want = (x.floor() as i32, y.floor() as i32);
                assert_eq!(floor2(DVec2::new(x, y)), want, "({x}, {y})");
            }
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
        for (periodic, wide, crowd) in cases {
            let n = if crowd { 400 } else { 60 };
            let mut g = if periodic {
                CellGrid::periodic(area, 1.0, n).unwrap()
            } else {
                CellGrid::new(area, 1.0, n)
            };
            g.set_wide(wide);
            let mut rng = crate::rng::stream(17, periodic as u64 + 2 * crowd as u64);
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
            let image = |d: DVec2| match g.periodicity() {
                Some(per) => per.image(d),
                None => d,
            };
            for k in 0..20_000 {
                let q = DVec2::new(-0.5 + 9.0 * u(), -0.5 + 9.0 * u());
                let r = 0.05 + 0.45 * u();
                let exclude = (k * 13 % (n + 20)) as u32;
                let brute = discs.iter().enumerate().any(|(i, &(p, rj))| {
                    let reach = r + rj;
                    i as u32 != exclude && image(q - p).length_squared() < reach * reach
                });
                assert_eq!(
                    g.overlaps_any(q, r, exclude),
                    brute,
                    "at {q}, r {r}, periodic {periodic}"
                );
            }
        }
    }

    #[test]
    fn overflowing_cell_grows_and_keeps_everyone() {
        let mut g = grid();
        for id in 0..20 {
            g.insert(id, DVec2::new(0.1 + 0.01 * id as f64, 0.2), 0.5);
        }
        assert_eq!(g.len(), 20);
        g.remove(7);
        g.relocate(3, DVec2::new(3.5, 3.5));
        assert_eq!(g.len(), 19);
        assert!(!g.contains(7));
        assert!(g.overlaps_any(DVec2::new(3.6, 3.6), 0.5, 99));
        assert!(!g.overlaps_any(DVec2::new(3.6, 3.6), 0.5, 3));
    }
}
