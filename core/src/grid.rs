//! A uniform cell grid for neighbour queries.
//!
//! Cells are squares of side at least the largest interaction range, so every
//! disc that can touch a point lies in the 3 × 3 block of cells around it.
//! Each cell holds up to `capacity` slots, stored contiguously with the
//! particle's position and radius, so a neighbour scan reads memory in order
//! and never looks up the particle store. When a cell overflows (soft discs
//! squeezed together, a user's exotic state) the grid rebuilds itself with
//! twice the capacity: rare, and never a failure.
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

/// Whether a disc of `radius` at `pos` overlaps one of `slots` other than
/// `exclude`; `image` maps a separation to the one to measure.
#[inline(always)]
fn any_overlap(
    slots: &[Slot],
    pos: DVec2,
    radius: f64,
    exclude: u32,
    image: impl Fn(DVec2) -> DVec2,
) -> bool {
    for s in slots {
        let d = image(pos - s.pos);
        let reach = radius + s.radius;
        if d.length_squared() < reach * reach && s.id != exclude {
            return true;
        }
    }
    false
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

/// One particle's entry in a cell.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(32))]
pub struct Slot {
    /// Centre.
    pub pos: DVec2,
    /// Radius.
    pub radius: f64,
    /// Particle id.
    pub id: u32,
}

const EMPTY: Slot = Slot {
    pos: DVec2::ZERO,
    radius: 0.0,
    id: NONE,
};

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
    capacity: usize,
    /// `log2(capacity)`: the capacity is a power of two, so slot → cell is a
    /// shift, not a division (the hot loop does it on every accepted move).
    shift: u32,
    count: Vec<u32>,
    slots: Vec<Slot>,
    home: Vec<u32>,
}

/// The most cells a grid has (about a million: 128 MiB of slots, room for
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
            capacity,
            shift: capacity.trailing_zeros(),
            count: vec![0; cells],
            slots: vec![EMPTY; cells * capacity],
            home: vec![NONE; n],
        }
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
        let q = (p - self.origin) * self.inv_cell;
        (fast_floor(q.x), fast_floor(q.y))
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

    /// Linear index of (clamped) cell coordinates.
    #[inline(always)]
    pub fn index(&self, (ix, iy): (i32, i32)) -> usize {
        (iy * self.nx + ix) as usize
    }

    /// Heap memory of the grid.
    pub fn heap_bytes(&self) -> usize {
        self.count.capacity() * 4
            + self.slots.capacity() * std::mem::size_of::<Slot>()
            + self.home.capacity() * 4
    }

    /// Whether particle `id` is in the grid.
    pub fn contains(&self, id: usize) -> bool {
        self.home[id] != NONE
    }

    /// The slot holding particle `id`, if it is in the grid.
    pub fn slot_of(&self, id: usize) -> Option<&Slot> {
        let slot = *self.home.get(id)?;
        (slot != NONE).then(|| &self.slots[slot as usize])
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
        self.slots[slot] = Slot {
            pos,
            radius,
            id: id as u32,
        };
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
            let moved = self.slots[last];
            self.slots[slot] = moved;
            self.home[moved.id as usize] = slot as u32;
        }
        self.slots[last] = EMPTY;
        self.count[cell] -= 1;
        self.home[id] = NONE;
    }

    /// Moves particle `id` (in the grid) to `pos`.
    #[inline(always)]
    pub fn relocate(&mut self, id: usize, pos: DVec2) {
        let slot = self.home[id] as usize;
        let cell = self.index(self.clamp(self.raw_coords(pos)));
        if slot >> self.shift == cell {
            self.slots[slot].pos = pos;
        } else {
            let radius = self.slots[slot].radius;
            self.remove(id);
            self.insert(id, pos, radius);
        }
    }

    /// Empties the grid.
    pub fn clear(&mut self) {
        self.count.fill(0);
        self.slots.fill(EMPTY);
        self.home.fill(NONE);
    }

    fn grow(&mut self) {
        let entries: Vec<Slot> = self
            .slots
            .iter()
            .copied()
            .filter(|s| s.id != NONE)
            .collect();
        self.capacity *= 2;
        self.shift += 1;
        self.count.fill(0);
        self.slots = vec![EMPTY; self.count.len() * self.capacity];
        self.home.fill(NONE);
        for s in entries {
            self.insert(s.id as usize, s.pos, s.radius);
        }
    }

    /// The occupied slots of one cell.
    #[inline(always)]
    pub fn cell_slots(&self, cell: usize) -> &[Slot] {
        let start = cell << self.shift;
        &self.slots[start..start + self.count[cell] as usize]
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
        let (ix, iy) = raw;
        // Interior cells (the common case): the 3 x 3 block is inside the grid,
        // needs no clamping, and in a periodic box no image either. (A grid
        // narrower than 3 cells has no interior: `nx - 2` is then 0 or wraps,
        // which the `min` turns into "never".)
        let (inner_x, inner_y) = ((self.nx - 2).max(0) as u32, (self.ny - 2).max(0) as u32);
        if ((ix - 1) as u32) < inner_x && ((iy - 1) as u32) < inner_y {
            let centre = (iy * self.nx + ix) as usize;
            let stride = self.nx as usize;
            debug_assert!(centre + stride + 1 < self.count.len());
            // SAFETY: `ix` and `iy` are interior (checked above), so every
            // cell of the block exists; a cell's occupied slots lie inside
            // `slots` by construction (count <= capacity).
            let cell_slots = |cell: usize| unsafe {
                let count = *self.count.get_unchecked(cell) as usize;
                let start = cell << self.shift;
                self.slots.get_unchecked(start..start + count)
            };
            // the centre row first: the nearest neighbours are most likely there
            for row in [centre, centre - stride, centre + stride] {
                if any_overlap(cell_slots(row), pos, radius, exclude, |d| d)
                    || any_overlap(cell_slots(row - 1), pos, radius, exclude, |d| d)
                    || any_overlap(cell_slots(row + 1), pos, radius, exclude, |d| d)
                {
                    return true;
                }
            }
            return false;
        }
        self.overlaps_any_edge(raw, pos, radius, exclude)
    }

    /// The 3 x 3 block of a cell on the edge of the grid: clamped, or wrapped
    /// around with minimum images when periodic.
    #[inline(never)]
    fn overlaps_any_edge(&self, raw: (i32, i32), pos: DVec2, radius: f64, exclude: u32) -> bool {
        if let Some(per) = &self.periodic {
            return self.overlaps_any_periodic(pos, radius, exclude, per);
        }
        let (cx, cy) = self.clamp(raw);
        let x0 = (cx - 1).max(0);
        let x1 = (cx + 1).min(self.nx - 1);
        let y0 = (cy - 1).max(0);
        let y1 = (cy + 1).min(self.ny - 1);
        for iy in y0..y1 + 1 {
            let row = (iy * self.nx) as usize;
            for ix in x0..x1 + 1 {
                if any_overlap(
                    self.cell_slots(row + ix as usize),
                    pos,
                    radius,
                    exclude,
                    |d| d,
                ) {
                    return true;
                }
            }
        }
        false
    }

    #[inline(never)]
    fn overlaps_any_periodic(&self, pos: DVec2, radius: f64, exclude: u32, per: &Periodic) -> bool {
        let (cx, cy) = self.clamp(self.raw_coords(pos));
        let xs = neighbours(cx, self.nx);
        for iy in neighbours(cy, self.ny) {
            let row = (iy * self.nx) as usize;
            for ix in xs {
                let slots = self.cell_slots(row + ix as usize);
                if any_overlap(slots, pos, radius, exclude, |d| per.image(d)) {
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
        if self.periodic.is_some() {
            let xs = neighbours(cx, self.nx);
            for iy in neighbours(cy, self.ny) {
                for ix in xs {
                    for s in self.cell_slots(self.index((ix, iy))) {
                        f(s);
                    }
                }
            }
            return;
        }
        for iy in (cy - 1).max(0)..(cy + 2).min(self.ny) {
            for ix in (cx - 1).max(0)..(cx + 2).min(self.nx) {
                for s in self.cell_slots(self.index((ix, iy))) {
                    f(s);
                }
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
