//! The fixed part of a system: its boundaries, compiled for fast queries.
//!
//! A scene is built once per scenario and shared (read-only) by all replicas.
//! Boundaries describe themselves as [`Primitive`]s (segments, arcs, solid
//! discs) where they can; for every cell of the scene's [`GridLayout`] the
//! scene lists the pieces a disc centred in that cell could touch, so the
//! overlap test of a disc far from every wall costs one empty-list check.
//! Every replica's neighbour grid uses the same layout.

use glam::DVec2;

use crate::boundary::{Boundary, Container};
use crate::error::FieldError;
use crate::geometry::{Aabb, Primitive, Surface};
use crate::grid::GridLayout;

/// The shape of one piece of a boundary surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shape {
    /// A built-in primitive, evaluated inline.
    Primitive(Primitive),
    /// A boundary without primitives, evaluated through its trait object
    /// (index into [`Scene::boundaries`]).
    Custom(u32),
}

/// One piece of a boundary surface, with its boundary's contact damping
/// factor (molecular dynamics; 1 for walls, 50 for the paper's lid).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Its shape.
    pub shape: Shape,
    /// Multiplies the contact law's damping.
    pub damping: f64,
}

/// Boundaries plus the grid layout they were compiled for.
#[derive(Debug, Clone)]
pub struct Scene {
    boundaries: Vec<Box<dyn Boundary>>,
    container: Option<Container>,
    area: Aabb,
    periodic: Option<Aabb>,
    layout: GridLayout,
    max_radius: f64,
    all: Vec<Piece>,
    cell_start: Vec<u32>,
    cell_pieces: Vec<Piece>,
}

/// The largest extent of any boundary, in units of the largest disc diameter.
pub const MAX_EXTENT: f64 = 1e7;

impl Scene {
    /// Compiles `boundaries` for discs of diameters `min_diameter` to
    /// `max_diameter` and grid cells of side at least `cell` (and at least
    /// `max_diameter`). Validates every boundary (errors are relative to the
    /// scenario root: `boundaries.1.height`).
    pub fn new(
        boundaries: Vec<Box<dyn Boundary>>,
        min_diameter: f64,
        max_diameter: f64,
        cell: f64,
    ) -> Result<Self, FieldError> {
        for (i, b) in boundaries.iter().enumerate() {
            b.validate()
                .map_err(|e| e.within(format!("boundaries.{i}")))?;
        }
        let container = find_container(&boundaries)?;
        check_fits(&boundaries, container, min_diameter)?;
        let extent = extent(&boundaries, max_diameter)?;
        let cell = cell.max(max_diameter);
        let (area, periodic, layout) = match find_periodic(&boundaries)? {
            Some((i, bx)) => {
                let layout = GridLayout::periodic(bx, cell)
                    .map_err(|m| FieldError::new(format!("boundaries.{i}"), m))?;
                (bx, Some(bx), layout)
            }
            None => {
                let area = extent.expand(2.0 * cell);
                (area, None, GridLayout::new(area, cell))
            }
        };
        let all = pieces(&boundaries);
        let max_radius = 0.5 * max_diameter;
        let (cell_start, cell_pieces) = cell_lists(&layout, &all, &boundaries, max_radius);
        Ok(Scene {
            container: container.map(|(c, _)| c),
            boundaries,
            area,
            periodic,
            layout,
            max_radius,
            all,
            cell_start,
            cell_pieces,
        })
    }

    /// The boundaries, in scenario order.
    pub fn boundaries(&self) -> &[Box<dyn Boundary>] {
        &self.boundaries
    }

    /// The container, if there is one.
    pub fn container(&self) -> Option<&Container> {
        self.container.as_ref()
    }

    /// The area covered by the grid (boundaries plus a margin).
    pub fn area(&self) -> Aabb {
        self.area
    }

    /// The cells of every replica's neighbour grid, and of the scene's own
    /// per-cell lists of pieces.
    pub fn layout(&self) -> &GridLayout {
        &self.layout
    }

    /// Grid cell side.
    pub fn cell_size(&self) -> f64 {
        self.layout.cell_size()
    }

    /// The largest disc radius the scene was compiled for.
    pub fn max_radius(&self) -> f64 {
        self.max_radius
    }

    /// The periodic box, if space is periodic.
    pub fn periodic(&self) -> Option<Aabb> {
        self.periodic
    }

    /// `p` wrapped into the periodic box (`p` itself when not periodic).
    #[inline(always)]
    pub fn wrap(&self, mut p: DVec2) -> DVec2 {
        if let Some(bx) = &self.periodic {
            let size = bx.size();
            if p.x < bx.min.x {
                p.x += size.x;
            } else if p.x >= bx.max.x {
                p.x -= size.x;
            }
            if p.y < bx.min.y {
                p.y += size.y;
            } else if p.y >= bx.max.y {
                p.y -= size.y;
            }
        }
        p
    }

    /// All pieces.
    pub fn pieces(&self) -> &[Piece] {
        &self.all
    }

    /// Whether the scene has any boundary pieces at all (a periodic box has none).
    #[inline(always)]
    pub fn has_pieces(&self) -> bool {
        !self.all.is_empty()
    }

    /// The pieces a disc centred at `p` can touch (of any radius up to
    /// [`Scene::max_radius`]).
    #[inline(always)]
    pub fn pieces_near(&self, p: DVec2) -> &[Piece] {
        self.pieces_near_cell(self.layout.raw_coords(p))
    }

    /// [`Scene::pieces_near`] a point of raw grid coordinates `coords`: that
    /// cell's list inside the grid, every piece outside it.
    #[inline(always)]
    pub(crate) fn pieces_near_cell(&self, coords: (i32, i32)) -> &[Piece] {
        if self.layout.in_grid(coords) {
            let cell = self.layout.index(coords);
            let (a, b) = (
                self.cell_start[cell] as usize,
                self.cell_start[cell + 1] as usize,
            );
            &self.cell_pieces[a..b]
        } else {
            &self.all
        }
    }

    /// Whether a disc of radius `r` at `p` overlaps one of `pieces`.
    #[inline(always)]
    pub fn pieces_overlap(&self, pieces: &[Piece], p: DVec2, r: f64) -> bool {
        for piece in pieces {
            let hit = match &piece.shape {
                Shape::Primitive(prim) => prim.overlaps(p, r),
                Shape::Custom(b) => self.boundaries[*b as usize].surface(p).distance < r,
            };
            if hit {
                return true;
            }
        }
        false
    }

    /// The surface of one piece as seen from `p`.
    #[inline]
    pub fn piece_surface(&self, piece: &Piece, p: DVec2) -> Surface {
        match &piece.shape {
            Shape::Primitive(prim) => prim.surface(p),
            Shape::Custom(b) => self.boundaries[*b as usize].surface(p),
        }
    }

    /// Whether every boundary has `p` on its permitted side.
    pub fn contains(&self, p: DVec2) -> bool {
        self.boundaries.iter().all(|b| b.contains(p))
    }

    /// Brute-force check, independent of the cell lists: the index of a
    /// boundary that a disc of radius `r` at `p` overlaps.
    pub fn overlapping_boundary(&self, p: DVec2, r: f64) -> Option<usize> {
        self.boundaries
            .iter()
            .position(|b| b.surface(p).distance < r)
    }
}

/// The container and its index: at most one boundary is one.
fn find_container(
    boundaries: &[Box<dyn Boundary>],
) -> Result<Option<(Container, usize)>, FieldError> {
    let mut container = None;
    for (i, b) in boundaries.iter().enumerate() {
        if let Some(c) = b.container() {
            if container.is_some() {
                return Err(FieldError::new(
                    format!("boundaries.{i}"),
                    "a second container (Hopper or box); a scenario has at most one",
                ));
            }
            container = Some((c, i));
        }
    }
    Ok(container)
}

/// Every boundary but the container checked against it ([`Boundary::check_fit`]).
fn check_fits(
    boundaries: &[Box<dyn Boundary>],
    container: Option<(Container, usize)>,
    min_diameter: f64,
) -> Result<(), FieldError> {
    for (i, b) in boundaries.iter().enumerate() {
        if container.map(|(_, ci)| ci) == Some(i) {
            continue;
        }
        let with = container
            .as_ref()
            .map(|(c, ci)| (c, boundaries[*ci].as_ref()));
        b.check_fit(with, min_diameter)
            .map_err(|e| e.within(format!("boundaries.{i}")))?;
    }
    Ok(())
}

/// The box holding every bounded boundary, each no larger than
/// [`MAX_EXTENT`] diameters: beyond that, positions lose the precision of a
/// trial step and the cell lists the memory of the machine.
fn extent(boundaries: &[Box<dyn Boundary>], max_diameter: f64) -> Result<Aabb, FieldError> {
    let limit = MAX_EXTENT * max_diameter;
    let mut area: Option<Aabb> = None;
    for (i, b) in boundaries.iter().enumerate() {
        let Some(bb) = b.bounds() else { continue };
        let size = bb.size();
        if !(size.x <= limit && size.y <= limit) {
            return Err(FieldError::new(
                format!("boundaries.{i}"),
                format!(
                    "spans {:.3e} x {:.3e}: more than {MAX_EXTENT:e} disc diameters (lengths are in units of the disc diameter)",
                    size.x, size.y
                ),
            ));
        }
        area = Some(area.map_or(bb, |a| a.union(bb)));
    }
    area.ok_or_else(|| {
        FieldError::new(
            "boundaries",
            "no boundary has a finite extent; add a container such as type = \"Hopper\"",
        )
    })
}

/// The periodic box and its boundary's index: at most one boundary has one.
fn find_periodic(boundaries: &[Box<dyn Boundary>]) -> Result<Option<(usize, Aabb)>, FieldError> {
    let mut periodic = None;
    for (i, b) in boundaries.iter().enumerate() {
        if let Some(bx) = b.periodic() {
            if periodic.is_some() {
                return Err(FieldError::new(
                    format!("boundaries.{i}"),
                    "a second periodic box; a scenario has at most one",
                ));
            }
            periodic = Some((i, bx));
        }
    }
    Ok(periodic)
}

/// Every boundary as pieces: its primitives, or itself as a custom piece.
fn pieces(boundaries: &[Box<dyn Boundary>]) -> Vec<Piece> {
    let mut all = Vec::new();
    for (i, b) in boundaries.iter().enumerate() {
        let damping = b.damping();
        match b.primitives() {
            Some(prims) => all.extend(prims.into_iter().map(|p| Piece {
                shape: Shape::Primitive(p),
                damping,
            })),
            None => all.push(Piece {
                shape: Shape::Custom(i as u32),
                damping,
            }),
        }
    }
    all
}

/// For every cell of `layout`, the pieces a disc of radius up to
/// `max_radius` centred in it could touch, as compressed rows: cell `c`'s
/// pieces are `pieces[start[c]..start[c + 1]]`.
fn cell_lists(
    layout: &GridLayout,
    all: &[Piece],
    boundaries: &[Box<dyn Boundary>],
    max_radius: f64,
) -> (Vec<u32>, Vec<Piece>) {
    let (nx, ny) = layout.dims();
    let mut start = Vec::with_capacity(layout.cells() + 1);
    let mut pieces = Vec::new();
    let reach = max_radius * (1.0 + 1e-9) + 1e-12;
    for iy in 0..ny {
        for ix in 0..nx {
            start.push(pieces.len() as u32);
            let cell = layout.cell_area(ix, iy);
            pieces.extend(all.iter().filter(|piece| match &piece.shape {
                Shape::Primitive(p) => p.distance_to_box(&cell) < reach,
                Shape::Custom(b) => boundaries[*b as usize].bounds().is_none_or(|bb| {
                    bb.distance(0.5 * (cell.min + cell.max)) < reach + 0.5 * cell.size().length()
                }),
            }));
        }
    }
    start.push(pieces.len() as u32);
    (start, pieces)
}
