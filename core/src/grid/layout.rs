//! How a rectangle is cut into cells: the one layout that the scene's
//! cell lists and every replica's [`super::CellGrid`] share, so that a
//! cell index means the same square to both.

use glam::DVec2;

use crate::geometry::Aabb;

/// The lengths of a periodic box.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodic {
    /// Box size.
    pub size: DVec2,
    pub(super) half: DVec2,
}

impl Periodic {
    fn new(size: DVec2) -> Self {
        Self {
            size,
            half: 0.5 * size,
        }
    }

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

/// The most cells a layout has (about a million: 116 MiB of grid slots,
/// room for a million dense discs). A larger area gets larger cells: slower
/// neighbour scans, same results.
pub const MAX_CELLS: i64 = 1 << 20;

/// A uniform grid of cells over an area: cells of side at least the
/// requested size that tile the area exactly, numbered row by row.
///
/// Points outside the area belong to the border cells;
/// in a periodic layout they wrap around instead.
///
/// ```
/// use discflow_core::{Aabb, DVec2, grid::GridLayout};
///
/// let layout = GridLayout::new(Aabb::new(DVec2::ZERO, DVec2::new(10.0, 4.0)), 1.2);
/// assert_eq!(layout.dims(), (8, 3));
/// assert!(layout.cell_size() >= 1.2);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridLayout {
    origin: DVec2,
    cell: DVec2,
    inv_cell: DVec2,
    periodic: Option<Periodic>,
    nx: i32,
    ny: i32,
    /// Interior cells along x and y, `n - 2` (0 for a grid narrower than 3
    /// cells): raw coordinates `i` are interior when `i - 1 < n - 2`, unsigned.
    inner: (u32, u32),
}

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
pub(super) fn neighbours(c: i32, n: i32) -> [i32; 3] {
    [
        if c == 0 { n - 1 } else { c - 1 },
        c,
        if c == n - 1 { 0 } else { c + 1 },
    ]
}

impl GridLayout {
    /// Cells of side at least `cell` over `area`, stretched to tile it.
    pub fn new(area: Aabb, cell: f64) -> Self {
        assert!(cell > 0.0 && cell.is_finite(), "cell size must be positive");
        let size = area.size();
        let nx = ((size.x / cell).floor() as i32).clamp(1, 1 << 14);
        let ny = ((size.y / cell).floor() as i32).clamp(1, 1 << 14);
        let (nx, ny) = limit_cells(nx, ny);
        // stretch the cells to tile the area exactly (never below `cell`)
        let cell = (size.x / nx as f64).max(size.y / ny as f64).max(cell);
        Self::with(area.min, DVec2::splat(cell), None, (nx, ny))
    }

    /// The periodic box `area`: cells of sides at least `cell` that tile it
    /// exactly, at least three along each side (else a disc would meet its
    /// own images); `Err` says why not.
    pub fn periodic(area: Aabb, cell: f64) -> Result<Self, String> {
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
        Ok(Self::with(
            area.min,
            cell,
            Some(Periodic::new(size)),
            (nx, ny),
        ))
    }

    fn with(origin: DVec2, cell: DVec2, periodic: Option<Periodic>, (nx, ny): (i32, i32)) -> Self {
        Self {
            origin,
            cell,
            inv_cell: DVec2::ONE / cell,
            periodic,
            nx,
            ny,
            inner: ((nx - 2).max(0) as u32, (ny - 2).max(0) as u32),
        }
    }

    /// Number of cells along x and y.
    pub fn dims(&self) -> (i32, i32) {
        (self.nx, self.ny)
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        (self.nx * self.ny) as usize
    }

    /// Shortest side of a cell.
    pub fn cell_size(&self) -> f64 {
        self.cell.x.min(self.cell.y)
    }

    /// The area of cell `(ix, iy)`.
    pub fn cell_area(&self, ix: i32, iy: i32) -> Aabb {
        let min = self.origin + DVec2::new(ix as f64, iy as f64) * self.cell;
        Aabb {
            min,
            max: min + self.cell,
        }
    }

    /// The periodic box, if the layout is periodic.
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

    /// Unclamped cell coordinates of `p`.
    #[inline(always)]
    pub(crate) fn raw_coords(&self, p: DVec2) -> (i32, i32) {
        super::kernels::floor2((p - self.origin) * self.inv_cell)
    }

    /// Whether raw coordinates fall inside the grid.
    #[inline(always)]
    pub(crate) fn in_grid(&self, (ix, iy): (i32, i32)) -> bool {
        (ix as u32) < self.nx as u32 && (iy as u32) < self.ny as u32
    }

    /// Coordinates clamped into the grid (wrapped around, when periodic).
    #[inline(always)]
    pub(crate) fn clamp(&self, (ix, iy): (i32, i32)) -> (i32, i32) {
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
    pub(crate) fn interior_index(&self, (ix, iy): (i32, i32)) -> Option<usize> {
        (((ix - 1) as u32) < self.inner.0 && ((iy - 1) as u32) < self.inner.1)
            .then(|| (iy * self.nx + ix) as usize)
    }

    /// Linear index of (clamped) cell coordinates.
    #[inline(always)]
    pub(crate) fn index(&self, (ix, iy): (i32, i32)) -> usize {
        (iy * self.nx + ix) as usize
    }

    /// The index of the cell `p` belongs to (clamped or wrapped).
    #[inline(always)]
    pub(crate) fn cell_of(&self, p: DVec2) -> usize {
        self.index(self.clamp(self.raw_coords(p)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_tile_the_area_and_stay_large_enough() {
        let l = GridLayout::new(Aabb::new(DVec2::new(-3.0, 1.0), DVec2::new(7.0, 4.0)), 1.1);
        let (nx, ny) = l.dims();
        assert_eq!((nx, ny), (9, 2));
        assert!(l.cell_size() >= 1.1);
        // the last cell ends at or beyond the far corner
        assert!(
            l.cell_area(nx - 1, ny - 1)
                .max
                .cmpge(DVec2::new(7.0, 4.0))
                .all()
        );
        // points outside clamp to the border cells
        assert_eq!(l.clamp(l.raw_coords(DVec2::new(-50.0, 50.0))), (0, ny - 1));
    }

    #[test]
    fn huge_areas_get_fewer_larger_cells() {
        let l = GridLayout::new(Aabb::new(DVec2::ZERO, DVec2::splat(1e5)), 1.0);
        assert!(l.cells() as i64 <= MAX_CELLS);
        assert!(l.cell_size() > 1.0);
    }

    #[test]
    fn periodic_layouts_wrap_and_refuse_small_boxes() {
        let area = Aabb::new(DVec2::ZERO, DVec2::splat(10.0));
        let l = GridLayout::periodic(area, 1.0).unwrap();
        assert_eq!(l.clamp((-1, 10)), (9, 0));
        assert!((l.image(DVec2::new(9.3, -9.0)) - DVec2::new(-0.7, 1.0)).length() < 1e-12);
        assert_eq!(neighbours(0, 10), [9, 0, 1]);
        assert!(GridLayout::periodic(area, 4.0).is_err());
    }
}
