//! Where the grid keeps its particles: a fixed number of slots per cell,
//! their centres four to a cache line ([`Line`]), radii and ids apart.

use glam::DVec2;

use super::kernels::{EMPTY_LINE, Line, has_avx};
use super::layout::GridLayout;

pub(super) const NONE: u32 = u32::MAX;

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

/// The neighbour grid of one replica: which particles are in which cell of
/// the scene's [`GridLayout`]. Owned by a [`crate::World`], kept in step
/// with its particles.
///
/// Each cell holds up to `capacity` slots (4, a power of two); the occupied
/// ones come first. When a cell overflows (soft discs squeezed together, a
/// user's exotic state) the grid rebuilds itself with twice the capacity:
/// rare, and never a failure. Points outside the layout's area belong to the
/// border cells; clamping never separates two points closer than one cell,
/// so queries stay exact.
#[derive(Debug, Clone)]
pub struct CellGrid {
    pub(super) layout: GridLayout,
    pub(super) capacity: usize,
    /// `log2(capacity)`: the capacity is a power of two, so slot → cell is a
    /// shift, not a division (the hot loop does it on every accepted move).
    pub(super) shift: u32,
    /// Occupied slots of each cell: they come first in the cell.
    pub(super) count: Vec<u32>,
    /// Slot centres, `capacity / 4` lines a cell.
    pub(super) lines: Vec<Line>,
    /// Slot radii and particle ids (`NONE` when unused).
    pub(super) radius: Vec<f64>,
    pub(super) id: Vec<u32>,
    /// The slot of each particle, `NONE` when it is not in the grid.
    pub(super) home: Vec<u32>,
    /// No radius in the grid is larger: the scan's first, shared test.
    pub(super) max_radius: f64,
    /// No radius put in since the last clear was smaller: when it equals
    /// `max_radius`, the shared test is exact for a disc of that radius.
    pub(super) min_radius: f64,
    /// Whether the processor has AVX: interior scans then take four lanes
    /// at once (same results).
    pub(super) wide: bool,
}

impl CellGrid {
    /// An empty grid with `layout`'s cells, for particles `0..n`.
    pub fn new(layout: GridLayout, n: usize) -> Self {
        let capacity = 4;
        let cells = layout.cells();
        Self {
            layout,
            capacity,
            shift: capacity.trailing_zeros(),
            count: vec![0; cells],
            lines: vec![EMPTY_LINE; cells * capacity / 4],
            radius: vec![0.0; cells * capacity],
            id: vec![NONE; cells * capacity],
            home: vec![NONE; n],
            max_radius: 0.0,
            min_radius: f64::INFINITY,
            wide: has_avx(),
        }
    }

    /// Turns the AVX scan off (or back on, where the processor has AVX), so
    /// that tests can compare the two paths on one machine.
    #[cfg(test)]
    pub(super) fn set_wide(&mut self, on: bool) {
        self.wide = on && has_avx();
    }

    /// The most particles a cell holds now (it grows when one overflows):
    /// [`CellGrid::for_each_near`] visits at most nine times as many.
    pub fn cell_capacity(&self) -> usize {
        self.capacity
    }

    /// The cells.
    pub fn layout(&self) -> &GridLayout {
        &self.layout
    }

    /// The separation `d` as the grid measures it: the minimum image in a
    /// periodic box, `d` itself otherwise.
    #[inline(always)]
    pub fn image(&self, d: DVec2) -> DVec2 {
        self.layout.image(d)
    }

    /// Heap memory of the grid.
    pub fn heap_bytes(&self) -> usize {
        self.count.capacity() * 4
            + self.lines.capacity() * std::mem::size_of::<Line>()
            + self.radius.capacity() * 8
            + self.id.capacity() * 4
            + self.home.capacity() * 4
    }

    /// Bytes of what an overlap query reads: the slots' centres and where
    /// each particle is.
    pub(crate) fn scan_bytes(&self) -> usize {
        self.lines.len() * std::mem::size_of::<Line>() + self.home.len() * 4
    }

    /// Asks for where particle `id` is in the grid ([`crate::hint::prefetch`]).
    #[inline(always)]
    pub(crate) fn prefetch_home(&self, id: usize) {
        crate::hint::prefetch(&self.home, id);
    }

    /// Asks for the centres of the 3 × 3 block of cells around cell `cell`
    /// (the first line of each cell: all of it at the usual capacity of
    /// four), which an overlap query there reads.
    #[inline(always)]
    pub(crate) fn prefetch_block(&self, cell: usize) {
        let per_cell = self.capacity / 4;
        let row = self.layout.dims().0 as usize * per_cell;
        let first = (cell * per_cell).wrapping_sub(per_cell);
        for start in [first.wrapping_sub(row), first, first.wrapping_add(row)] {
            for k in 0..3 {
                crate::hint::prefetch(&self.lines, start.wrapping_add(k * per_cell));
            }
        }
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
    pub(super) fn slot(&self, slot: usize) -> Slot {
        Slot {
            pos: self.centre(slot),
            radius: self.radius[slot],
            id: self.id[slot],
        }
    }

    /// The occupied slots of one cell.
    #[inline(always)]
    pub(super) fn cell_slots(&self, cell: usize) -> std::ops::Range<usize> {
        let start = cell << self.shift;
        start..start + self.count[cell] as usize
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
        let cell = self.layout.cell_of(pos);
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
        self.min_radius = self.min_radius.min(radius);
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
        self.relocate_to_cell(id, pos, self.layout.cell_of(pos));
    }

    /// [`CellGrid::relocate`] given the index of the cell `pos` falls in.
    #[inline(always)]
    pub(crate) fn relocate_to_cell(&mut self, id: usize, pos: DVec2, cell: usize) {
        debug_assert_eq!(cell, self.layout.cell_of(pos));
        let slot = self.home[id] as usize;
        if slot >> self.shift == cell {
            self.set_centre(slot, pos);
        } else {
            let radius = self.radius[slot];
            self.remove(id);
            self.insert(id, pos, radius);
        }
    }

    /// The cell particle `id` (in the grid) is in.
    #[inline(always)]
    pub(crate) fn home_cell(&self, id: usize) -> usize {
        self.home[id] as usize >> self.shift
    }

    /// The cell particle `id` is in, if it is in the grid.
    #[inline(always)]
    pub(crate) fn home_cell_of(&self, id: usize) -> Option<usize> {
        match self.home.get(id) {
            Some(&slot) if slot != NONE => Some(slot as usize >> self.shift),
            _ => None,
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
        self.min_radius = f64::INFINITY;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Aabb;

    #[test]
    fn overflowing_cell_grows_and_keeps_everyone() {
        let layout = GridLayout::new(Aabb::new(DVec2::new(-5.0, -5.0), DVec2::new(5.0, 5.0)), 1.0);
        let mut g = CellGrid::new(layout, 64);
        for id in 0..20 {
            g.insert(id, DVec2::new(0.1 + 0.01 * id as f64, 0.2), 0.5);
        }
        assert_eq!(g.len(), 20);
        assert!(g.capacity > 4);
        g.remove(7);
        g.relocate(3, DVec2::new(3.5, 3.5));
        assert_eq!(g.len(), 19);
        assert!(!g.contains(7));
        assert_eq!(g.slot_of(3).map(|s| s.pos), Some(DVec2::new(3.5, 3.5)));
        assert!(g.overlaps_any(DVec2::new(3.6, 3.6), 0.5, 99));
        assert!(!g.overlaps_any(DVec2::new(3.6, 3.6), 0.5, 3));
    }
}
