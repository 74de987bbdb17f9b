//! The fixed part of a system: its boundaries, compiled for fast queries.
//!
//! A scene is built once per scenario and shared (read-only) by all replicas.
//! Built-in boundaries arrive as [`Primitive`]s; for every grid cell the
//! scene lists the pieces a disc centred in that cell could touch, so the
//! overlap test of a disc far from every wall costs one empty-list check.

use glam::DVec2;

use crate::boundary::{Boundary, Container};
use crate::error::FieldError;
use crate::geometry::{Aabb, Primitive, Surface};
use crate::grid::CellGrid;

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
    cell: f64,
    requested_cell: f64,
    max_radius: f64,
    dims: (i32, i32),
    all: Vec<Piece>,
    cell_start: Vec<u32>,
    cell_pieces: Vec<Piece>,
}

/// The largest extent of any boundary, in units of the largest disc diameter.
pub const MAX_EXTENT: f64 = 1e7;

impl Scene {
    /// Compiles `boundaries` for discs up to `max_diameter` and a grid of
    /// cells of side `cell` (at least `max_diameter`). Validates every
    /// boundary (errors are relative to the scenario root: `boundaries.1.height`).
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

        let mut all = Vec::new();
        let mut area: Option<Aabb> = None;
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
            if let Some(bb) = b.bounds() {
                area = Some(area.map_or(bb, |a| a.union(bb)));
            }
        }
        let Some(area) = area else {
            return Err(FieldError::new(
                "boundaries",
                "no boundary has a finite extent; add a container such as type = \"Hopper\"",
            ));
        };
        // beyond this, positions lose the precision of a trial step and the
        // cell lists the memory of the machine
        let limit = MAX_EXTENT * max_diameter;
        for (i, b) in boundaries.iter().enumerate() {
            if let Some(bb) = b.bounds() {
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
            }
        }
        let cell = cell.max(max_diameter);
        let mut periodic = None;
        let mut periodic_at = 0;
        for (i, b) in boundaries.iter().enumerate() {
            if let Some(bx) = b.periodic() {
                periodic_at = i;
                if periodic.is_some() {
                    return Err(FieldError::new(
                        format!("boundaries.{i}"),
                        "a second periodic box; a scenario has at most one",
                    ));
                }
                periodic = Some(bx);
            }
        }
        let (area, template) = match periodic {
            Some(bx) => {
                let grid = CellGrid::periodic_layout(bx, cell)
                    .map_err(|m| FieldError::new(format!("boundaries.{periodic_at}"), m))?;
                (bx, grid)
            }
            None => {
                let area = area.expand(2.0 * cell);
                (area, CellGrid::layout(area, cell))
            }
        };
        let dims = template.dims();
        let max_radius = 0.5 * max_diameter;
        let mut scene = Scene {
            container: container.map(|(c, _)| c),
            boundaries,
            area,
            periodic,
            cell: template.cell_size(),
            requested_cell: cell,
            max_radius,
            dims,
            all,
            cell_start: Vec::with_capacity((dims.0 * dims.1) as usize + 1),
            cell_pieces: Vec::new(),
        };
        let reach = max_radius * (1.0 + 1e-9) + 1e-12;
        for iy in 0..dims.1 {
            for ix in 0..dims.0 {
                scene.cell_start.push(scene.cell_pieces.len() as u32);
                let cell_area = template.cell_area(ix, iy);
                for piece in &scene.all {
                    let near = match &piece.shape {
                        Shape::Primitive(p) => p.distance_to_box(&cell_area) < reach,
                        Shape::Custom(b) => {
                            scene.boundaries[*b as usize].bounds().is_none_or(|bb| {
                                bb.distance(0.5 * (cell_area.min + cell_area.max))
                                    < reach + 0.5 * cell_area.size().length()
                            })
                        }
                    };
                    if near {
                        scene.cell_pieces.push(*piece);
                    }
                }
            }
        }
        scene.cell_start.push(scene.cell_pieces.len() as u32);
        Ok(scene)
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

    /// Grid cell side.
    pub fn cell_size(&self) -> f64 {
        self.cell
    }

    /// The largest disc radius the scene was compiled for.
    pub fn max_radius(&self) -> f64 {
        self.max_radius
    }

    /// An empty grid with this scene's layout, for `n` particles.
    pub fn new_grid(&self, n: usize) -> CellGrid {
        match self.periodic {
            // validated in `Scene::new`
            Some(bx) => CellGrid::periodic(bx, self.requested_cell, n)
                .unwrap_or_else(|_| CellGrid::new(bx, self.requested_cell, n)),
            None => CellGrid::new(self.area, self.requested_cell, n),
        }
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

    /// The pieces a disc at a point of raw grid coordinates `coords` can
    /// touch: that cell's list inside the grid, every piece outside it.
    #[inline(always)]
    pub fn pieces_near(&self, coords: (i32, i32)) -> &[Piece] {
        let (ix, iy) = coords;
        if (ix as u32) < self.dims.0 as u32 && (iy as u32) < self.dims.1 as u32 {
            let cell = (iy * self.dims.0 + ix) as usize;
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
