//! Sites: where the particles of a lattice model may be, one at most on
//! each (exclusion).
//!
//! A disc model's world indexes its particles in a cell grid; a lattice
//! model's world indexes them on sites. The lattice itself — which sites
//! there are, where they lie, which are open — is the model's
//! ([`SiteSet`], built once per scenario by [`crate::Model::sites`]); the
//! world keeps, per replica, the occupancy of every site and each
//! particle's site ([`Sites`]), and keeps both in step with the particles'
//! positions, which are always the centres of their sites. So placements,
//! reinjection rules, perturbations and observers work on a lattice world
//! through the same [`crate::World`] calls as on discs: `overlaps(i, p)`
//! says whether the site at `p` is closed or taken, `move_to(i, p)` moves
//! `i` onto it.
//!
//! Sites are addressed by row and column ([`Site`]); a lattice stores each
//! row's columns over a range of its own, closed beyond the open ones, so
//! that the neighbours of every open site are stored sites (no bounds to
//! check in a hop) and a hopper's lattice holds little more than its open
//! sites.

use std::fmt::Debug;
use std::ops::Range;
use std::sync::Arc;

use glam::DVec2;

/// A site is open: a particle may sit on it.
pub const OPEN: u8 = 1;
/// A site is an exit: a particle that hops onto it has left the system.
pub const EXIT: u8 = 2;
/// A particle sits on the site.
pub const OCCUPIED: u8 = 4;
/// The bits of a site's state a model may use for itself (an orientation
/// of the particle on it). [`Sites::hop`] moves them with the particle;
/// `occupy`, `vacate` and `clear` leave them as they are, for the model to
/// keep.
pub const MODEL_BITS: u8 = !(OPEN | EXIT | OCCUPIED);

/// Whether a site of this state is open and empty.
#[inline(always)]
pub const fn is_free_state(state: u8) -> bool {
    state & (OPEN | OCCUPIED) == OPEN
}

/// A site: its row and column, in one word (the row in the high half).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Site(pub u64);

impl Site {
    /// No site (a particle waiting outside).
    pub const NONE: Site = Site(u64::MAX);

    /// The site of row `row`, column `col`.
    #[inline(always)]
    pub const fn new(row: u32, col: u32) -> Self {
        Site(((row as u64) << 32) | col as u64)
    }

    /// Its row.
    #[inline(always)]
    pub const fn row(self) -> u32 {
        (self.0 >> 32) as u32
    }

    /// Its column.
    #[inline(always)]
    pub const fn col(self) -> u32 {
        self.0 as u32
    }
}

/// A hop to a neighbouring site. A square lattice has all eight (the
/// diagonals too); a triangular one the six that are not straight up or
/// down. `Down` and the `Down…` directions lower the row by one (gravity
/// points down).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Direction {
    /// Same row, next column.
    Right,
    /// Same row, column before.
    Left,
    /// Row above, same column (square lattice).
    Up,
    /// Row below, same column (square lattice).
    Down,
    /// Row above, to the right.
    UpRight,
    /// Row above, to the left.
    UpLeft,
    /// Row below, to the right.
    DownRight,
    /// Row below, to the left.
    DownLeft,
}

impl Direction {
    /// Every direction, in this order: the index of a direction in it is
    /// [`Direction::index`].
    pub const ALL: [Direction; 8] = [
        Direction::Right,
        Direction::Left,
        Direction::Up,
        Direction::Down,
        Direction::UpRight,
        Direction::UpLeft,
        Direction::DownRight,
        Direction::DownLeft,
    ];

    /// Its place in [`Direction::ALL`].
    #[inline(always)]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// The way back.
    pub const fn opposite(self) -> Direction {
        match self {
            Direction::Right => Direction::Left,
            Direction::Left => Direction::Right,
            Direction::Up => Direction::Down,
            Direction::Down => Direction::Up,
            Direction::UpRight => Direction::DownLeft,
            Direction::UpLeft => Direction::DownRight,
            Direction::DownRight => Direction::UpLeft,
            Direction::DownLeft => Direction::UpRight,
        }
    }

    /// Its name in scenario files (`down_left`).
    pub const fn name(self) -> &'static str {
        match self {
            Direction::Right => "right",
            Direction::Left => "left",
            Direction::Up => "up",
            Direction::Down => "down",
            Direction::UpRight => "up_right",
            Direction::UpLeft => "up_left",
            Direction::DownRight => "down_right",
            Direction::DownLeft => "down_left",
        }
    }
}

/// The sites of a lattice model, built once per scenario and shared by its
/// replicas (read-only).
///
/// Contract: rows `0..rows()`; row `r` stores the columns `columns(r)`, and
/// every stored site has a slot `0..slots()` ([`SiteSet::slot`]) with static
/// flags ([`OPEN`], [`EXIT`], or none: closed). Every neighbour of an open
/// site, in every direction of the lattice, is a stored site (or wraps
/// around, on a periodic lattice). [`SiteSet::locate`] finds the stored
/// site nearest a point and [`SiteSet::position`] gives a site's centre,
/// each the inverse of the other on centres, bit for bit.
pub trait SiteSet: Debug + Send + Sync {
    /// What lattice it is, for messages ("triangular lattice of spacing 1").
    fn describe(&self) -> String;

    /// The distance between neighbouring sites: the diameter of a particle
    /// on the lattice.
    fn spacing(&self) -> f64;

    /// The directions a particle can hop in.
    fn directions(&self) -> &'static [Direction];

    /// Number of rows.
    fn rows(&self) -> u32;

    /// The columns stored in row `row`.
    fn columns(&self, row: u32) -> Range<u32>;

    /// Number of stored sites.
    fn slots(&self) -> usize;

    /// The slot of a stored site.
    fn slot(&self, site: Site) -> usize;

    /// The static flags of slot `slot`: [`OPEN`], [`EXIT`] or 0.
    fn flags(&self, slot: usize) -> u8;

    /// The centre of a site.
    fn position(&self, site: Site) -> DVec2;

    /// The stored site nearest `p` (`None` beyond the stored rows and
    /// columns).
    fn locate(&self, p: DVec2) -> Option<Site>;

    /// The neighbour of `site` in `direction`, if the lattice has that
    /// direction and the neighbour is stored.
    fn neighbour(&self, site: Site, direction: Direction) -> Option<Site>;
}

/// One replica's occupancy of a lattice: each site's state and each
/// particle's site. Owned by a [`crate::World`] on sites, kept in step with
/// its particles.
#[derive(Debug, Clone)]
pub struct Sites {
    set: Arc<dyn SiteSet>,
    /// Per slot: its static flags, [`OCCUPIED`], and the model's bits.
    pub state: Vec<u8>,
    /// Per particle: its site ([`Site::NONE`] while it waits outside).
    pub site: Vec<Site>,
}

impl Sites {
    /// Empty sites of `set` for `n` particles.
    pub fn new(set: Arc<dyn SiteSet>, n: usize) -> Self {
        let state = (0..set.slots()).map(|k| set.flags(k)).collect();
        Self {
            set,
            state,
            site: vec![Site::NONE; n],
        }
    }

    /// The lattice.
    pub fn set(&self) -> &Arc<dyn SiteSet> {
        &self.set
    }

    /// Whether particle `i` could sit on `site`: open, and empty or its own.
    pub fn free_for(&self, i: usize, site: Site) -> bool {
        let s = self.state[self.set.slot(site)];
        s & OPEN != 0 && (s & OCCUPIED == 0 || self.site[i] == site)
    }

    /// Whether `site` is open and empty.
    pub fn is_free(&self, site: Site) -> bool {
        is_free_state(self.state[self.set.slot(site)])
    }

    /// Puts particle `i` (on no site) on `site`.
    pub fn occupy(&mut self, i: usize, site: Site) {
        let k = self.set.slot(site);
        self.state[k] |= OCCUPIED;
        self.site[i] = site;
    }

    /// Takes particle `i` off its site, if it has one.
    pub fn vacate(&mut self, i: usize) {
        let site = std::mem::replace(&mut self.site[i], Site::NONE);
        if site != Site::NONE {
            let k = self.set.slot(site);
            self.state[k] &= !OCCUPIED;
        }
    }

    /// Moves particle `i` from its site to `to` (open and empty), its
    /// site's [`MODEL_BITS`] with it.
    pub fn hop(&mut self, i: usize, to: Site) {
        debug_assert!(self.site[i] != Site::NONE, "particle {i} is on no site");
        debug_assert!(self.is_free(to), "the site hopped to is not open and empty");
        let from = self.set.slot(self.site[i]);
        let bits = self.state[from] & MODEL_BITS;
        self.state[from] &= !(OCCUPIED | MODEL_BITS);
        let k = self.set.slot(to);
        self.state[k] = (self.state[k] & !MODEL_BITS) | OCCUPIED | bits;
        self.site[i] = to;
    }

    /// Every site empty, every particle on none (the model's bits kept).
    pub fn clear(&mut self) {
        for s in &mut self.state {
            *s &= !OCCUPIED;
        }
        self.site.fill(Site::NONE);
    }

    /// Heap memory.
    pub fn heap_bytes(&self) -> usize {
        self.state.capacity() + self.site.capacity() * 8
    }
}
