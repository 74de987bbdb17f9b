//! Square and triangular lattices rasterised from a scene's boundaries.
//!
//! Spacing `a`; row `j` (any integer) lies at `y_j = a/2 + j h`, with
//! `h = a` on the square lattice and `h = √3 a / 2` on the triangular one;
//! columns at `x = k a` in even rows and, on the triangular lattice,
//! `x = (k + 1/2) a` in odd rows. A site is **open** when a disc of
//! diameter `a` on it overlaps no boundary (the overlap rule of the disc
//! models: closer to a surface than its radius) and its centre is inside
//! the container (every boundary's `contains`, and below the container's
//! top border). A site whose centre has left by the scenario's exit rule
//! (below the exit line: row −1 of a hopper, the first row below `H` of a
//! cut hopper) and where such a disc overlaps no boundary is an **exit**,
//! kept where a hop from an open site reaches it. Every other site is
//! closed. So a hopper, a cut hopper, an obstacle or a user's boundary
//! needs no code of its own to become a lattice.
//!
//! In a periodic box the lattice wraps around: the box must hold a whole
//! number of columns and of rows (an even number on the triangular lattice,
//! whose odd rows are shifted).
//!
//! Storage: each row keeps the columns from one before the first open or
//! exit site of it and of the rows beside it to one after their last, so a
//! hop from an open site never leaves the stored sites, and a hopper's
//! lattice is little more than its open sites: one byte of state per
//! stored site.

use discflow_core::sites::{Direction, EXIT, OPEN, Site, SiteSet};
use discflow_core::{DVec2, ExitRule, FieldError, Scene};
use serde::{Deserialize, Serialize};

/// Which lattice.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LatticeKind {
    /// Square, with diagonal neighbours: eight directions.
    Square,
    /// Triangular: six neighbours, odd rows shifted by half a spacing.
    #[default]
    Triangular,
    /// The square lattice turned by 45°: four neighbours, on the diagonals
    /// (rows `a / √2` apart, columns `√2 a`, odd rows shifted by half).
    Tilted,
}

const SQUARE: [Direction; 8] = Direction::ALL;
const TILTED: [Direction; 4] = [
    Direction::UpRight,
    Direction::UpLeft,
    Direction::DownRight,
    Direction::DownLeft,
];
const TRIANGULAR: [Direction; 6] = [
    Direction::Right,
    Direction::Left,
    Direction::UpRight,
    Direction::UpLeft,
    Direction::DownRight,
    Direction::DownLeft,
];

impl LatticeKind {
    /// Its name in scenario files.
    pub fn name(self) -> &'static str {
        match self {
            LatticeKind::Square => "square",
            LatticeKind::Triangular => "triangular",
            LatticeKind::Tilted => "tilted",
        }
    }

    /// The distance between columns for spacing `a`.
    pub fn column_width(self, a: f64) -> f64 {
        match self {
            LatticeKind::Tilted => std::f64::consts::SQRT_2 * a,
            _ => a,
        }
    }

    /// Whether odd rows are shifted by half a column.
    pub fn staggered(self) -> bool {
        self != LatticeKind::Square
    }

    /// The distance between rows for spacing `a`.
    pub fn row_height(self, a: f64) -> f64 {
        match self {
            LatticeKind::Square => a,
            LatticeKind::Triangular => 0.5 * 3f64.sqrt() * a,
            LatticeKind::Tilted => std::f64::consts::FRAC_1_SQRT_2 * a,
        }
    }

    /// The directions a particle can hop in.
    pub fn directions(self) -> &'static [Direction] {
        match self {
            LatticeKind::Square => &SQUARE,
            LatticeKind::Triangular => &TRIANGULAR,
            LatticeKind::Tilted => &TILTED,
        }
    }

    /// The row and column steps of `direction` from a site whose row `j`
    /// is odd or not (the lattice's own row index, not a stored row's);
    /// `None` when the lattice has no such direction.
    #[inline(always)]
    pub fn step(self, direction: Direction, odd: bool) -> Option<(i32, i32)> {
        use Direction::*;
        match self {
            LatticeKind::Square => Some(match direction {
                Right => (0, 1),
                Left => (0, -1),
                Up => (1, 0),
                Down => (-1, 0),
                UpRight => (1, 1),
                UpLeft => (1, -1),
                DownRight => (-1, 1),
                DownLeft => (-1, -1),
            }),
            LatticeKind::Triangular | LatticeKind::Tilted => {
                // an even row's neighbours above and below sit half a
                // column to its left and right: columns k - 1 and k; an
                // odd row's: columns k and k + 1
                let o = i32::from(odd);
                match direction {
                    Right | Left if self == LatticeKind::Tilted => None,
                    Right => Some((0, 1)),
                    Left => Some((0, -1)),
                    UpRight => Some((1, o)),
                    UpLeft => Some((1, o - 1)),
                    DownRight => Some((-1, o)),
                    DownLeft => Some((-1, o - 1)),
                    Up | Down => None,
                }
            }
        }
    }
}

/// A lattice rasterised from a scene: which sites there are and which are
/// open or exits. Built once per scenario; every replica's occupancy
/// ([`discflow_core::Sites`]) refers to it.
#[derive(Debug, Clone)]
pub struct RasterLattice {
    kind: LatticeKind,
    a: f64,
    h: f64,
    /// The distance between columns.
    c: f64,
    /// The lattice's row and column indices (`j`, `k`) of stored row 0 and
    /// column 0.
    row0: i64,
    col0: i64,
    /// Per stored row: its first and end (exclusive) stored columns.
    lo: Vec<u32>,
    hi: Vec<u32>,
    /// Per stored row: the slot of its column 0, so that a site's slot is
    /// `base[row] + col` (wrapping).
    base: Vec<u32>,
    flags: Vec<u8>,
    /// A periodic lattice's rows and columns (every row stores them all).
    wrap: Option<(u32, u32)>,
    /// The parity of the lattice's row of stored row 0.
    parity0: u32,
    open: usize,
    exits: usize,
}

/// The most sites a lattice may have: beyond, its rasterisation alone
/// would take more than 4 GB.
pub const MAX_SITES: u64 = 1 << 32;

impl RasterLattice {
    /// The lattice `kind` of spacing `a` over `scene`, its exits by `exit`.
    /// The error names the field (`spacing`, relative to the model) and says
    /// what is wrong: no open site, a periodic box that does not hold whole
    /// rows and columns, too many sites.
    pub fn rasterise(
        kind: LatticeKind,
        a: f64,
        scene: &Scene,
        exit: &ExitRule,
    ) -> Result<Self, FieldError> {
        let h = kind.row_height(a);
        let lattice = match scene.periodic() {
            Some(bx) => Self::periodic(kind, a, h, scene, exit, bx)?,
            None => Self::open_space(kind, a, h, scene, exit)?,
        };
        if lattice.open == 0 {
            return Err(FieldError::new(
                "spacing",
                format!(
                    "the {} lattice of spacing {a} has no open site: a disc of diameter {a} fits nowhere inside the boundaries",
                    kind.name()
                ),
            ));
        }
        Ok(lattice)
    }

    /// The centre of the lattice's site in row `j`, column `k`.
    fn centre(kind: LatticeKind, a: f64, h: f64, j: i64, k: i64) -> DVec2 {
        let c = kind.column_width(a);
        let shift = if kind.staggered() && j.rem_euclid(2) == 1 {
            0.5 * c
        } else {
            0.0
        };
        DVec2::new(k as f64 * c + shift, 0.5 * a + j as f64 * h)
    }

    /// How a point is classified: its static flags.
    fn classify(scene: &Scene, exit: &ExitRule, top: f64, p: DVec2, r: f64) -> u8 {
        if scene.pieces_overlap(scene.pieces_near(p), p, r) {
            return 0;
        }
        if exit.has_left(p) {
            return EXIT;
        }
        if p.y < top && scene.contains(p) {
            OPEN
        } else {
            0
        }
    }

    /// Whether a hop from `from` to `to` crosses no boundary: the sites at
    /// both ends overlap none, but a hop past a corner can pass through a
    /// wall (a flat floor's outer corner on the square lattice: the site
    /// below and outside it only touches the floor and the side wall).
    /// Points every `a/64` along the hop must keep `a/50` from every
    /// boundary, so that any crossing is seen (the sample nearest to it
    /// lies within `a/90`).
    fn clear_hop(scene: &Scene, from: DVec2, to: DVec2, a: f64) -> bool {
        const SAMPLES: usize = 64;
        (1..SAMPLES).all(|k| {
            let p = from.lerp(to, k as f64 / SAMPLES as f64);
            !scene.pieces_overlap(scene.pieces_near(p), p, a / 50.0)
        })
    }

    fn check_size(rows: u64, cols: u64, a: f64) -> Result<(), FieldError> {
        let sites = rows.saturating_mul(cols);
        if sites > MAX_SITES {
            return Err(FieldError::new(
                "spacing",
                format!(
                    "a lattice of spacing {a} over the scene has {rows} × {cols} = {sites} sites, more than the {MAX_SITES} discflow can hold (its rasterisation alone would take {:.1} GB): use a larger spacing or a smaller container",
                    sites as f64 / 1e9
                ),
            ));
        }
        if let Some(free) = available_memory()
            && sites.saturating_mul(2) > free
        {
            return Err(FieldError::new(
                "spacing",
                format!(
                    "a lattice of spacing {a} over the scene has {rows} × {cols} = {sites} sites; rasterising it needs about {:.1} GB, more than the {:.1} GB of memory free: use a larger spacing or a smaller container",
                    2.0 * sites as f64 / 1e9,
                    free as f64 / 1e9
                ),
            ));
        }
        Ok(())
    }

    /// A lattice over open space (no periodic box).
    fn open_space(
        kind: LatticeKind,
        a: f64,
        h: f64,
        scene: &Scene,
        exit: &ExitRule,
    ) -> Result<Self, FieldError> {
        let area = scene.area();
        // the lattice's rows and columns over the area, two more each side
        let j_lo = ((area.min.y - 0.5 * a) / h).floor() as i64 - 2;
        let j_hi = ((area.max.y - 0.5 * a) / h).ceil() as i64 + 2;
        let c = kind.column_width(a);
        let k_lo = (area.min.x / c).floor() as i64 - 2;
        let k_hi = (area.max.x / c).ceil() as i64 + 2;
        let (nr, nc) = ((j_hi - j_lo + 1) as u64, (k_hi - k_lo + 1) as u64);
        Self::check_size(nr, nc, a)?;
        let (nr, nc) = (nr as usize, nc as usize);
        let top = scene.container().map_or(f64::INFINITY, |c| c.top);
        let r = 0.5 * a;
        let mut dense = vec![0u8; nr * nc];
        for (row, line) in dense.chunks_mut(nc).enumerate() {
            let j = j_lo + row as i64;
            for (col, cell) in line.iter_mut().enumerate() {
                let p = Self::centre(kind, a, h, j, k_lo + col as i64);
                *cell = Self::classify(scene, exit, top, p, r);
            }
        }
        // beyond the boundaries' extent the lattice is closed: nothing on
        // the raster's border, so every open site's neighbours are in it
        for row in 0..nr {
            for col in 0..nc {
                if row == 0 || col == 0 || row == nr - 1 || col == nc - 1 {
                    dense[row * nc + col] = 0;
                }
            }
        }
        // an exit counts where a hop from an open site reaches it
        let is = |row: usize, col: usize, flag: u8| dense[row * nc + col] & flag != 0;
        let mut reached = vec![false; nr * nc];
        for row in 1..nr - 1 {
            let odd = (j_lo + row as i64).rem_euclid(2) == 1;
            for col in 1..nc - 1 {
                if !is(row, col, OPEN) {
                    continue;
                }
                for &d in kind.directions() {
                    if let Some((dr, dc)) = kind.step(d, odd) {
                        let (r2, c2) = (
                            (row as i64 + dr as i64) as usize,
                            (col as i64 + dc as i64) as usize,
                        );
                        if is(r2, c2, EXIT)
                            && !reached[r2 * nc + c2]
                            && Self::clear_hop(
                                scene,
                                Self::centre(kind, a, h, j_lo + row as i64, k_lo + col as i64),
                                Self::centre(kind, a, h, j_lo + r2 as i64, k_lo + c2 as i64),
                                a,
                            )
                        {
                            reached[r2 * nc + c2] = true;
                        }
                    }
                }
            }
        }
        for (cell, reached) in dense.iter_mut().zip(&reached) {
            if *cell == EXIT && !reached {
                *cell = 0;
            }
        }
        // the rows that hold an open site, and one more each side
        let any = |row: usize| {
            dense[row * nc..(row + 1) * nc]
                .iter()
                .any(|&f| f & OPEN != 0)
        };
        let Some(first) = (0..nr).find(|&r| any(r)) else {
            return Ok(Self::empty(kind, a, h));
        };
        let last = (0..nr).rev().find(|&r| any(r)).unwrap_or(first);
        let (first, last) = (first.saturating_sub(1), (last + 1).min(nr - 1));
        // each row's extent of open and exit sites
        let extent = |row: usize| -> Option<(usize, usize)> {
            let line = &dense[row * nc..(row + 1) * nc];
            let lo = line.iter().position(|&f| f != 0)?;
            let hi = line.iter().rposition(|&f| f != 0)?;
            Some((lo, hi))
        };
        let extents: Vec<Option<(usize, usize)>> = (0..nr).map(extent).collect();
        let rows = last - first + 1;
        let (mut lo, mut hi, mut base) = (
            Vec::with_capacity(rows),
            Vec::with_capacity(rows),
            Vec::with_capacity(rows),
        );
        let mut flags = Vec::new();
        for row in first..=last {
            let near = [
                row.checked_sub(1),
                Some(row),
                (row + 1 < nr).then_some(row + 1),
            ];
            let union = near
                .iter()
                .flatten()
                .filter_map(|&r| extents[r])
                .reduce(|x, y| (x.0.min(y.0), x.1.max(y.1)));
            let (l, e) = match union {
                Some((l, h2)) => (l.saturating_sub(1), (h2 + 2).min(nc)),
                None => (0, 0),
            };
            lo.push(l as u32);
            hi.push(e as u32);
            base.push((flags.len() as u32).wrapping_sub(l as u32));
            flags.extend_from_slice(&dense[row * nc + l..row * nc + e]);
        }
        Ok(Self::finish(Self {
            kind,
            a,
            h,
            c: kind.column_width(a),
            row0: j_lo + first as i64,
            col0: k_lo,
            lo,
            hi,
            base,
            flags,
            wrap: None,
            parity0: 0,
            open: 0,
            exits: 0,
        }))
    }

    /// A lattice that wraps around the periodic box `bx`.
    fn periodic(
        kind: LatticeKind,
        a: f64,
        h: f64,
        scene: &Scene,
        exit: &ExitRule,
        bx: discflow_core::Aabb,
    ) -> Result<Self, FieldError> {
        let size = bx.size();
        let whole = |length: f64, step: f64| {
            let n = (length / step).round();
            ((length / step - n).abs() <= 1e-9 * n.max(1.0) && n >= 1.0).then_some(n as u64)
        };
        let c = kind.column_width(a);
        let cols = whole(size.x, c).ok_or_else(|| {
            FieldError::new(
                "spacing",
                format!(
                    "a periodic lattice must fit the box a whole number of times: its width {} is not a multiple of the column width {c}",
                    size.x
                ),
            )
        })?;
        let rows = whole(size.y, h)
            .filter(|r| !kind.staggered() || r % 2 == 0)
            .ok_or_else(|| {
                let what = if kind.staggered() {
                    format!("an even number of rows of height {h} (odd rows are shifted)")
                } else {
                    format!("a multiple of the spacing {a}")
                };
                FieldError::new(
                    "spacing",
                    format!(
                        "a periodic lattice must fit the box a whole number of times: its height {} is not {what}",
                        size.y
                    ),
                )
            })?;
        Self::check_size(rows, cols, a)?;
        let j0 = ((bx.min.y - 0.5 * a) / h - 1e-9).ceil() as i64;
        let k0 = (bx.min.x / c - 1e-9).ceil() as i64;
        let r = 0.5 * a;
        let mut flags = Vec::with_capacity((rows * cols) as usize);
        for row in 0..rows as i64 {
            for col in 0..cols as i64 {
                let p = Self::centre(kind, a, h, j0 + row, k0 + col);
                flags.push(Self::classify(scene, exit, f64::INFINITY, p, r));
            }
        }
        let (rows, cols) = (rows as u32, cols as u32);
        Ok(Self::finish(Self {
            kind,
            a,
            h,
            c: kind.column_width(a),
            row0: j0,
            col0: k0,
            lo: vec![0; rows as usize],
            hi: vec![cols; rows as usize],
            base: (0..rows).map(|r| r * cols).collect(),
            flags,
            wrap: Some((rows, cols)),
            parity0: 0,
            open: 0,
            exits: 0,
        }))
    }

    /// A lattice of no sites (to ask a kernel registry about types).
    pub(crate) fn placeholder() -> Self {
        Self::empty(
            LatticeKind::Triangular,
            1.0,
            LatticeKind::Triangular.row_height(1.0),
        )
    }

    fn empty(kind: LatticeKind, a: f64, h: f64) -> Self {
        Self {
            kind,
            a,
            h,
            c: kind.column_width(a),
            row0: 0,
            col0: 0,
            lo: Vec::new(),
            hi: Vec::new(),
            base: Vec::new(),
            flags: Vec::new(),
            wrap: None,
            parity0: 0,
            open: 0,
            exits: 0,
        }
    }

    fn finish(mut self) -> Self {
        self.parity0 = self.row0.rem_euclid(2) as u32;
        self.open = self.flags.iter().filter(|&&f| f & OPEN != 0).count();
        self.exits = self.flags.iter().filter(|&&f| f & EXIT != 0).count();
        self
    }

    /// Which lattice.
    pub fn kind(&self) -> LatticeKind {
        self.kind
    }

    /// Open sites.
    pub fn open_sites(&self) -> usize {
        self.open
    }

    /// Exit sites a hop from an open site reaches.
    pub fn exit_sites(&self) -> usize {
        self.exits
    }

    /// Whether the lattice wraps around a periodic box.
    pub fn is_periodic(&self) -> bool {
        self.wrap.is_some()
    }

    /// The slot of a stored site (no check).
    #[inline(always)]
    pub fn slot_of(&self, site: Site) -> usize {
        self.base[site.row() as usize].wrapping_add(site.col()) as usize
    }

    /// The slot of `site` if it is stored.
    #[inline(always)]
    pub fn try_slot(&self, site: Site) -> Option<usize> {
        let r = site.row() as usize;
        let (lo, hi) = (*self.lo.get(r)?, self.hi[r]);
        (lo <= site.col() && site.col() < hi).then(|| self.slot_of(site))
    }

    /// Whether the lattice's row of stored row `row` is odd.
    #[inline(always)]
    pub fn odd(&self, row: u32) -> bool {
        (row ^ self.parity0) & 1 == 1
    }

    /// The centre of a site: the same numbers as the rasterisation's.
    #[inline(always)]
    pub fn centre_of(&self, site: Site) -> DVec2 {
        let j = self.row0 + site.row() as i64;
        let k = self.col0 + site.col() as i64;
        let shift = if self.kind != LatticeKind::Square && self.odd(site.row()) {
            0.5 * self.c
        } else {
            0.0
        };
        DVec2::new(k as f64 * self.c + shift, 0.5 * self.a + j as f64 * self.h)
    }

    /// The neighbour of `site` in `direction` (wrapping around on a
    /// periodic lattice), if the lattice has that direction. For an open
    /// site it is always stored.
    #[inline(always)]
    pub fn step(&self, site: Site, direction: Direction) -> Option<Site> {
        let (dr, dc) = self.kind.step(direction, self.odd(site.row()))?;
        let (row, col) = (site.row() as i64 + dr as i64, site.col() as i64 + dc as i64);
        match self.wrap {
            Some((rows, cols)) => Some(Site::new(
                row.rem_euclid(rows as i64) as u32,
                col.rem_euclid(cols as i64) as u32,
            )),
            None => {
                let r = usize::try_from(row).ok().filter(|&r| r < self.lo.len())?;
                let c = u32::try_from(col).ok()?;
                (self.lo[r] <= c && c < self.hi[r]).then_some(Site::new(r as u32, c))
            }
        }
    }

    /// The stored flags, by slot.
    pub fn flag_slice(&self) -> &[u8] {
        &self.flags
    }

    /// The slot of each stored row's column 0 (wrapping).
    pub fn row_bases(&self) -> &[u32] {
        &self.base
    }

    /// Every stored site with its flags, row by row.
    pub fn sites_with_flags(&self) -> impl Iterator<Item = (Site, u8)> + '_ {
        (0..self.lo.len() as u32).flat_map(move |r| {
            (self.lo[r as usize]..self.hi[r as usize]).map(move |c| {
                let s = Site::new(r, c);
                (s, self.flags[self.slot_of(s)])
            })
        })
    }
}

impl SiteSet for RasterLattice {
    fn describe(&self) -> String {
        format!(
            "{} lattice of spacing {} ({} open sites)",
            self.kind.name(),
            self.a,
            self.open
        )
    }

    fn spacing(&self) -> f64 {
        self.a
    }

    fn directions(&self) -> &'static [Direction] {
        self.kind.directions()
    }

    fn rows(&self) -> u32 {
        self.lo.len() as u32
    }

    fn columns(&self, row: u32) -> std::ops::Range<u32> {
        self.lo[row as usize]..self.hi[row as usize]
    }

    fn slots(&self) -> usize {
        self.flags.len()
    }

    fn slot(&self, site: Site) -> usize {
        self.slot_of(site)
    }

    fn flags(&self, slot: usize) -> u8 {
        self.flags[slot]
    }

    fn position(&self, site: Site) -> DVec2 {
        self.centre_of(site)
    }

    fn locate(&self, p: DVec2) -> Option<Site> {
        let j = ((p.y - 0.5 * self.a) / self.h).round() as i64;
        let row = u32::try_from(j - self.row0)
            .ok()
            .filter(|&r| (r as usize) < self.lo.len())?;
        let shift = if self.kind.staggered() && j.rem_euclid(2) == 1 {
            0.5 * self.c
        } else {
            0.0
        };
        let k = ((p.x - shift) / self.c).round() as i64;
        let col = u32::try_from(k - self.col0).ok()?;
        let r = row as usize;
        (self.lo[r] <= col && col < self.hi[r]).then_some(Site::new(row, col))
    }

    fn neighbour(&self, site: Site, direction: Direction) -> Option<Site> {
        self.step(site, direction)
    }
}

/// The memory the system says is available, in bytes (Linux); `None`
/// where it does not say.
fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
