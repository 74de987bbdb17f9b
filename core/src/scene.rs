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
use crate::geometry::{Aabb, Foot, Primitive, Surface};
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

/// One piece of a boundary surface: its shape, its boundary, and its joints
/// with the pieces before and after it on the same path. Kept to nine
/// words: the overlap test walks the pieces of a cell on every trial near
/// a wall.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    /// Its shape.
    pub shape: Shape,
    /// Its boundary (index in [`Scene::boundaries`]).
    boundary: u16,
    /// Whether its start is the end of the piece before it on one path
    /// (that piece owns the joint).
    joined_before: bool,
    /// The piece (index in [`Scene::pieces`]) that continues its path from
    /// its end; `NO_PIECE` if none.
    next: u32,
}

const NO_PIECE: u32 = u32::MAX;

/// The most boundaries a scene has.
pub const MAX_BOUNDARIES: usize = u16::MAX as usize;

impl Piece {
    fn new(shape: Shape, boundary: usize) -> Self {
        Self {
            shape,
            boundary: boundary as u16,
            joined_before: false,
            next: NO_PIECE,
        }
    }

    /// The index of its boundary in [`Scene::boundaries`].
    pub fn boundary(&self) -> usize {
        self.boundary as usize
    }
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
    /// Each boundary's factor on the contact damping.
    damping: Vec<f64>,
    all: Vec<Piece>,
    cell_start: Vec<u32>,
    cell_pieces: Vec<Piece>,
    /// The index in `all` of each entry of `cell_pieces`.
    cell_piece_ids: Vec<u32>,
}

/// The largest extent of any boundary, in units of the largest disc diameter.
pub const MAX_EXTENT: f64 = 1e7;

impl Scene {
    /// Compiles `boundaries` for discs of diameters `min_diameter` to
    /// `max_diameter` and grid cells of side at least `cell` (a world with
    /// a cell grid needs `cell >= max_diameter`; one on sites does not).
    /// Validates every boundary (errors are relative to the scenario root:
    /// `boundaries.1.height`).
    pub fn new(
        boundaries: Vec<Box<dyn Boundary>>,
        min_diameter: f64,
        max_diameter: f64,
        cell: f64,
    ) -> Result<Self, FieldError> {
        if boundaries.len() > MAX_BOUNDARIES {
            return Err(FieldError::new(
                "boundaries",
                format!(
                    "expected at most {MAX_BOUNDARIES} boundaries, got {}",
                    boundaries.len()
                ),
            ));
        }
        for (i, b) in boundaries.iter().enumerate() {
            b.validate()
                .map_err(|e| e.within(format!("boundaries.{i}")))?;
        }
        let container = at_most_one(&boundaries, |b| b.container(), "container (Hopper or box)")?;
        check_fits(&boundaries, container, min_diameter)?;
        let extent = extent(&boundaries, max_diameter)?;
        let (area, periodic, layout) =
            match at_most_one(&boundaries, |b| b.periodic(), "periodic box")? {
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
        let (cell_start, cell_piece_ids) = cell_lists(&layout, &all, &boundaries, max_radius);
        let cell_pieces = cell_piece_ids.iter().map(|&k| all[k as usize]).collect();
        Ok(Scene {
            container: container.map(|(_, c)| c),
            damping: boundaries.iter().map(|b| b.damping()).collect(),
            boundaries,
            area,
            periodic,
            layout,
            max_radius,
            all,
            cell_start,
            cell_pieces,
            cell_piece_ids,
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
    pub fn wrap(&self, p: DVec2) -> DVec2 {
        match &self.periodic {
            Some(bx) => bx.wrap(p),
            None => p,
        }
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
            self.pieces_of_cell(self.layout.index(coords))
        } else {
            &self.all
        }
    }

    /// [`Scene::pieces_near`] a point of the grid's cell `cell`.
    #[inline(always)]
    pub(crate) fn pieces_of_cell(&self, cell: usize) -> &[Piece] {
        &self.cell_pieces[self.cell_range(cell)]
    }

    /// Asks the processor to start loading where cell `cell`'s pieces are
    /// listed. A hint: it changes no result.
    #[inline(always)]
    pub(crate) fn prefetch_cell(&self, cell: usize) {
        crate::hint::prefetch(&self.cell_start, cell);
    }

    /// Where cell `cell`'s entries are in `cell_pieces` and `cell_piece_ids`.
    #[inline(always)]
    fn cell_range(&self, cell: usize) -> std::ops::Range<usize> {
        self.cell_start[cell] as usize..self.cell_start[cell + 1] as usize
    }

    /// Calls `f` with the surface and the damping factor of every piece a
    /// disc of radius `r` at `p` touches (closer than `r`): the contacts of
    /// the mirror-image law (molecular dynamics). Each face the disc touches
    /// counts; the joint of two consecutive pieces of one path counts once,
    /// and not at all when the disc touches a face beside it, so a disc
    /// sliding over a joint feels one wall, as on a single piece.
    #[inline]
    pub fn contacts(&self, p: DVec2, r: f64, f: impl FnMut(Surface, f64)) {
        self.contacts_among(self.pieces_near(p), p, r, f);
    }

    /// The indices, ascending, of the pieces that a disc of radius `r`
    /// could touch while its centre stays within `slack` of `p`, appended
    /// to `out`. They are a subsequence of every list [`Scene::contacts`]
    /// walks for such a disc, in its order, so [`Scene::contacts_among_ids`]
    /// over them finds the same contacts in the same order. (Molecular
    /// dynamics asks once per Verlet-list build, with `slack` half the skin,
    /// instead of looking up a cell on every step.)
    pub fn pieces_within(&self, p: DVec2, r: f64, slack: f64, out: &mut Vec<u32>) {
        let begin = out.len();
        let reach = (r + slack) * (1.0 + 1e-9) + 1e-12;
        let (lo, hi) = (
            self.layout.raw_coords(p - DVec2::splat(slack)),
            self.layout.raw_coords(p + DVec2::splat(slack)),
        );
        let near = |k: u32| match &self.all[k as usize].shape {
            // a distance to a set changes no faster than its point moves
            Shape::Primitive(prim) => {
                let d = prim.contact(p).0.distance;
                d.is_nan() || d < reach
            }
            Shape::Custom(_) => true,
        };
        if self.layout.in_grid(lo) && self.layout.in_grid(hi) && self.periodic.is_none() {
            // every point within slack of p lies in one of these cells, and
            // a cell's list holds every piece a disc centred in it can touch
            for iy in lo.1..=hi.1 {
                for ix in lo.0..=hi.0 {
                    let ids = &self.cell_piece_ids[self.cell_range(self.layout.index((ix, iy)))];
                    out.extend(ids.iter().copied().filter(|&k| near(k)));
                }
            }
            out[begin..].sort_unstable();
            let mut kept = begin;
            for k in begin..out.len() {
                if k == begin || out[k] != out[kept - 1] {
                    out[kept] = out[k];
                    kept += 1;
                }
            }
            out.truncate(kept);
        } else {
            out.extend((0..self.all.len() as u32).filter(|&k| near(k)));
        }
    }

    /// [`Scene::contacts`] over the pieces of the given indices (from
    /// [`Scene::pieces_within`]).
    #[inline(always)]
    pub fn contacts_among_ids(
        &self,
        ids: &[u32],
        p: DVec2,
        r: f64,
        mut f: impl FnMut(Surface, f64),
    ) {
        self.contacts_among_ids_keyed(ids, p, r, |_, s, damping| f(s, damping));
    }

    /// [`Scene::contacts_among_ids`], each contact with the index of its
    /// piece (what a contact's history is kept under).
    #[inline(always)]
    pub fn contacts_among_ids_keyed(
        &self,
        ids: &[u32],
        p: DVec2,
        r: f64,
        mut f: impl FnMut(u32, Surface, f64),
    ) {
        for &k in ids {
            let piece = &self.all[k as usize];
            if let Some(s) = self.touch(piece, p, r) {
                f(k, s, self.damping[piece.boundary()]);
            }
        }
    }

    /// [`Scene::contacts`] over every piece, without the cell lists (for
    /// tests).
    pub fn contacts_brute(&self, p: DVec2, r: f64, f: impl FnMut(Surface, f64)) {
        self.contacts_among(&self.all, p, r, f);
    }

    #[inline(always)]
    fn contacts_among(&self, pieces: &[Piece], p: DVec2, r: f64, mut f: impl FnMut(Surface, f64)) {
        for piece in pieces {
            if let Some(s) = self.touch(piece, p, r) {
                f(s, self.damping[piece.boundary()]);
            }
        }
    }

    /// The contact of a disc of radius `r` at `p` with `piece`, if it
    /// counts (see [`Scene::contacts`]).
    #[inline(always)]
    fn touch(&self, piece: &Piece, p: DVec2, r: f64) -> Option<Surface> {
        let (s, foot) = match &piece.shape {
            Shape::Primitive(prim) => prim.contact(p),
            Shape::Custom(b) => (self.boundaries[*b as usize].surface(p), Foot::Inside),
        };
        if s.distance.is_nan() || s.distance >= r {
            return None;
        }
        match foot {
            Foot::Start if piece.joined_before => None,
            Foot::End if piece.next != NO_PIECE => {
                let beside = match &self.all[piece.next as usize].shape {
                    Shape::Primitive(prim) => {
                        let (t, foot) = prim.contact(p);
                        foot == Foot::Inside && t.distance < r
                    }
                    Shape::Custom(_) => false,
                };
                (!beside).then_some(s)
            }
            _ => Some(s),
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

/// What at most one boundary has (a container, a periodic box) and the
/// index of that boundary; a second one is an error naming `what`.
fn at_most_one<T>(
    boundaries: &[Box<dyn Boundary>],
    has: impl Fn(&dyn Boundary) -> Option<T>,
    what: &str,
) -> Result<Option<(usize, T)>, FieldError> {
    let mut found = None;
    for (i, b) in boundaries.iter().enumerate() {
        if let Some(t) = has(b.as_ref()) {
            if found.is_some() {
                return Err(FieldError::new(
                    format!("boundaries.{i}"),
                    format!("a second {what}; a scenario has at most one"),
                ));
            }
            found = Some((i, t));
        }
    }
    Ok(found)
}

/// Every boundary but the container checked against it ([`Boundary::check_fit`]).
fn check_fits(
    boundaries: &[Box<dyn Boundary>],
    container: Option<(usize, Container)>,
    min_diameter: f64,
) -> Result<(), FieldError> {
    for (i, b) in boundaries.iter().enumerate() {
        if container.map(|(ci, _)| ci) == Some(i) {
            continue;
        }
        let with = container
            .as_ref()
            .map(|(ci, c)| (c, boundaries[*ci].as_ref()));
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

/// Every boundary as pieces: its primitives, or itself as a custom piece.
fn pieces(boundaries: &[Box<dyn Boundary>]) -> Vec<Piece> {
    let mut all = Vec::new();
    for (i, b) in boundaries.iter().enumerate() {
        match b.primitives() {
            Some(prims) => {
                let first = all.len();
                all.extend(
                    prims
                        .into_iter()
                        .map(|p| Piece::new(Shape::Primitive(p), i)),
                );
                join_paths(&mut all[first..], first);
            }
            None => all.push(Piece::new(Shape::Custom(i as u32), i)),
        }
    }
    all
}

/// Links the joints of one boundary's pieces (the first at index `base`):
/// consecutive pieces where one ends where the next starts form a path, and
/// a path whose last piece ends at its start is closed.
fn join_paths(pieces: &mut [Piece], base: usize) {
    let ends = |p: &Piece| match &p.shape {
        Shape::Primitive(prim) => prim.path_ends(),
        Shape::Custom(_) => None,
    };
    let meet = |a: DVec2, b: DVec2| (a - b).length() <= 1e-9 * (1.0 + a.length());
    let mut run = 0;
    for k in 0..pieces.len() {
        let this = ends(&pieces[k]);
        let next = pieces.get(k + 1).and_then(ends);
        match (this, next) {
            (Some((_, end)), Some((start, _))) if meet(end, start) => {
                pieces[k].next = (base + k + 1) as u32;
                pieces[k + 1].joined_before = true;
            }
            _ => {
                // the path [run, k] ends here: closed if it returns to its start
                let first = ends(&pieces[run]).map(|e| e.0);
                if let (Some((_, end)), Some(start)) = (this, first)
                    && k > run
                    && meet(end, start)
                {
                    pieces[k].next = (base + run) as u32;
                    pieces[run].joined_before = true;
                }
                run = k + 1;
            }
        }
    }
}

/// For every cell of `layout`, the pieces a disc of radius up to
/// `max_radius` centred in it could touch, as compressed rows of indices
/// into `all`, ascending: cell `c`'s pieces are `ids[start[c]..start[c + 1]]`.
fn cell_lists(
    layout: &GridLayout,
    all: &[Piece],
    boundaries: &[Box<dyn Boundary>],
    max_radius: f64,
) -> (Vec<u32>, Vec<u32>) {
    let (nx, ny) = layout.dims();
    let mut start = Vec::with_capacity(layout.cells() + 1);
    let mut pieces = Vec::new();
    let reach = max_radius * (1.0 + 1e-9) + 1e-12;
    for iy in 0..ny {
        for ix in 0..nx {
            start.push(pieces.len() as u32);
            let cell = layout.cell_area(ix, iy);
            pieces.extend(
                (0..all.len() as u32).filter(|&k| match &all[k as usize].shape {
                    Shape::Primitive(p) => p.distance_to_box(&cell) < reach,
                    Shape::Custom(b) => boundaries[*b as usize].bounds().is_none_or(|bb| {
                        bb.distance(0.5 * (cell.min + cell.max))
                            < reach + 0.5 * cell.size().length()
                    }),
                }),
            );
        }
    }
    start.push(pieces.len() as u32);
    (start, pieces)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Path, nearest_surface};
    use serde::{Deserialize, Serialize};

    /// A wall along a path, for the contact rules.
    #[derive(Debug, Clone, Serialize, Deserialize)]
    struct Along(Path, bool);

    #[typetag::serde]
    impl Boundary for Along {
        fn surface(&self, p: DVec2) -> Surface {
            nearest_surface(&self.primitives().unwrap(), p)
        }
        fn primitives(&self) -> Option<Vec<Primitive>> {
            self.0.primitives(self.1).ok()
        }
    }

    fn contacts(points: &[(f64, f64)], closed: bool, at: (f64, f64)) -> Vec<f64> {
        let path = Path::polyline(
            &points
                .iter()
                .map(|&(x, y)| DVec2::new(x, y))
                .collect::<Vec<_>>(),
        );
        let scene = Scene::new(vec![Box::new(Along(path, closed))], 1.0, 1.0, 1.0).unwrap();
        let mut out = Vec::new();
        let p = DVec2::new(at.0, at.1);
        scene.contacts(p, 0.5, |s, _| out.push(s.distance));
        let mut brute = Vec::new();
        scene.contacts_brute(p, 0.5, |s, _| brute.push(s.distance));
        assert_eq!(out, brute, "cell lists and all pieces agree");
        out
    }

    #[test]
    fn pieces_within_a_slack_find_the_contacts_of_every_point_in_it() {
        // a zigzag with a concave and a convex corner, an arc and a loose
        // segment: joints, arcs and pieces in several cells
        use crate::geometry::PathStep;
        let zig = Path(vec![
            PathStep::To(DVec2::new(-6.0, 3.0)),
            PathStep::To(DVec2::new(-2.0, -1.0)),
            PathStep::To(DVec2::new(0.0, 1.5)),
            PathStep::Arc {
                centre: DVec2::new(2.0, 1.5),
                angle: -2.5,
            },
            PathStep::To(DVec2::new(5.0, -3.0)),
        ]);
        let loose = Path::polyline(&[DVec2::new(-4.0, -4.0), DVec2::new(3.0, -4.5)]);
        let scene = Scene::new(
            vec![Box::new(Along(zig, false)), Box::new(Along(loose, false))],
            0.5,
            1.0,
            1.3,
        )
        .unwrap();
        let (slack, mut ids, mut found) = (0.15, Vec::new(), 0);
        let mut rng = crate::rng::stream(3, 0);
        let mut u = |a: f64, b: f64| a + (b - a) * crate::rng::uniform(&mut rng);
        for _ in 0..20_000 {
            let p = DVec2::new(u(-8.0, 7.0), u(-6.0, 5.0));
            let r = u(0.25, 0.5);
            let q = p + DVec2::from_angle(u(0.0, 6.3)) * u(0.0, slack);
            ids.clear();
            scene.pieces_within(p, r, slack, &mut ids);
            assert!(ids.windows(2).all(|w| w[0] < w[1]), "ascending, no repeats");
            let (mut cells, mut listed) = (Vec::new(), Vec::new());
            scene.contacts(q, r, |s, d| cells.push((s.distance, s.normal, d)));
            scene.contacts_among_ids(&ids, q, r, |s, d| listed.push((s.distance, s.normal, d)));
            assert_eq!(cells, listed, "at {q} (slack around {p}), r = {r}");
            found += cells.len();
        }
        assert!(found > 1000, "the points touch the walls often ({found})");
    }

    #[test]
    fn pieces_stay_small() {
        // the Monte Carlo overlap test walks a cell's pieces on every trial
        // near a wall: an arc is no larger than a segment, a piece nine words
        assert_eq!(std::mem::size_of::<Primitive>(), 64);
        assert_eq!(std::mem::size_of::<Piece>(), 72);
    }

    #[test]
    fn a_joint_counts_once_and_faces_each() {
        // an outer (convex) corner: the disc touches the shared point once
        let convex = contacts(&[(-5.0, 0.0), (0.0, 0.0), (0.0, -5.0)], false, (0.3, 0.3));
        assert_eq!(convex.len(), 1);
        assert!((convex[0] - 0.18f64.sqrt()).abs() < 1e-12);
        // an inner (concave) corner: two walls, two contacts
        let concave = contacts(&[(5.0, 0.0), (0.0, 0.0), (0.0, 5.0)], false, (0.3, 0.2));
        assert_eq!(concave.len(), 2);
        // a straight wall cut in two: a disc over the cut feels one wall
        let straight = contacts(&[(-5.0, 0.0), (0.0, 0.0), (5.0, 0.0)], false, (0.0, 0.3));
        assert_eq!(straight, [0.3]);
        let near = contacts(&[(-5.0, 0.0), (0.0, 0.0), (5.0, 0.0)], false, (0.1, 0.3));
        assert_eq!(near.len(), 1);
        // the ends of an open path are ordinary contacts; a closed one has
        // a joint where it closes
        assert_eq!(
            contacts(&[(0.0, 0.0), (5.0, 0.0)], false, (-0.3, 0.0)).len(),
            1
        );
        let square = [(0.0, 0.0), (4.0, 0.0), (4.0, 4.0), (0.0, 4.0)];
        assert_eq!(contacts(&square, true, (-0.3, -0.3)).len(), 1);
        assert_eq!(contacts(&square, false, (-0.3, -0.3)).len(), 1);
        assert_eq!(contacts(&square, true, (0.3, 0.2)).len(), 2);
    }
}
