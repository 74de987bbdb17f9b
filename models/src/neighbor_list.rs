//! A Verlet neighbour list with a skin, built from the cell grid.

use discflow_core::grid::CellGrid;
use discflow_core::{DVec2, ParticleState, World};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Pairs `(i, j)`, `i < j`, closer than `r_i + r_j + skin` at the last
/// build, stored per `i` (compressed rows). Valid while no particle has
/// moved more than half the skin since the build: then no pair outside the
/// list can touch.
///
/// The references need not date from the same build: the list is valid
/// while every pair it lacks was farther apart than their radii and the
/// skin at their references, and every boundary piece a particle's wall
/// row lacks was out of its reach within half a skin of its reference. A
/// build makes that so for all; [`NeighborList::update`] moves a few
/// particles' references and adds the pairs that keep it so.
///
/// Every entry is below the number of rows ([`NeighborList::rows`]): the
/// force loop relies on it to skip bounds checks. [`NeighborList::build`]
/// takes the entries from the grid; a list read back from a checkpoint must
/// pass [`NeighborList::fits`] before it is used.
///
/// With them, the particles near a boundary: for each, the pieces it can
/// touch before the next build ([`discflow_core::Scene::pieces_within`]),
/// so that the others look up no boundary at all on a step.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct NeighborList {
    skin: f64,
    /// Row `i` is `list[start[i]..end[i]]`, with room up to `start[i + 1]`
    /// for pairs [`NeighborList::update`] adds.
    start: Vec<u32>,
    #[serde(default)]
    end: Vec<u32>,
    list: Vec<u32>,
    reference: Vec<DVec2>,
    builds: u64,
    #[serde(default)]
    updates: u64,
    /// Derived from `reference` ([`NeighborList::index_walls`]), not saved.
    #[serde(skip)]
    walls: WallRows,
    /// The active particles at their references, for
    /// [`NeighborList::update`]'s search (the world's grid is not the
    /// list's to trust: a reinjection or a user's perturbation moves
    /// particles in it). Derived from `reference`, not saved.
    #[serde(skip)]
    at_reference: Option<CellGrid>,
}

/// Particles (or rows) per task when one replica's step is split over
/// threads: about 64 tasks, so that any pool stays busy, and never so few
/// particles that a task costs less than its scheduling. (Which particles
/// share a task never changes a result.)
pub(crate) fn per_task(n: usize) -> usize {
    (n / 64).clamp(64, 4096)
}

/// Room left in each row of a build for the pairs that
/// [`NeighborList::update`] adds before the next.
const ROOM: usize = 2;

/// Appends the rows of `rows` to `start` and `end` (each row's start and
/// end, relative to `list`) and `list`, each row followed by [`ROOM`]
/// free entries.
fn find_rows(
    world: &World,
    skin: f64,
    rows: std::ops::Range<usize>,
    (start, end): (&mut Vec<u32>, &mut Vec<u32>),
    list: &mut Vec<u32>,
) {
    let (p, grid) = (world.particles(), world.grid());
    // room for the particles of a 3 x 3 block
    let block = 9 * grid.cell_capacity() + ROOM;
    let mut next = list.len();
    for i in rows {
        start.push(next as u32);
        if p.state[i] == ParticleState::Active {
            if list.len() < next + block {
                // doubling: a handful of fills a build, not one a row
                list.resize((next + block).max(2 * list.len()), 0);
            }
            let (xi, ri, begin) = (p.position[i], p.radius[i], next);
            next += grid.ids_within(xi, ri, skin, i, &mut list[next..next + block]);
            // ascending j: the order a row's forces are summed in
            list[begin..next].sort_unstable();
        }
        end.push(next as u32);
        if list.len() < next + ROOM {
            list.resize((next + ROOM).max(2 * list.len()), 0);
        }
        // the scan leaves candidates it did not keep there
        list[next..next + ROOM].fill(0);
        next += ROOM;
    }
    list.truncate(next);
}

/// Particles near a boundary, ascending, and the pieces each can touch:
/// particle `near[k]`'s pieces are `pieces[start[k]..start[k + 1]]`.
#[derive(Debug, Clone, Default)]
struct WallRows {
    near: Vec<u32>,
    start: Vec<u32>,
    pieces: Vec<u32>,
}

impl NeighborList {
    /// An empty list with the given skin.
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            ..Default::default()
        }
    }

    /// The skin.
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// How many times the list was built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Rebuilds from the current positions (re-indexes the world's grid).
    /// The grid's cells must be at least `d_max + skin` wide. `parallel`:
    /// the rows are found on all threads of the current pool (the same
    /// list).
    pub fn build(&mut self, world: &mut World, parallel: bool) {
        world.rebuild_grid();
        let n = world.len();
        self.start.clear();
        self.end.clear();
        self.list.clear();
        self.start.reserve(n + 1);
        self.end.reserve(n);
        if parallel {
            let (skin, world) = (self.skin, &*world);
            let per = per_task(n);
            let chunks: Vec<(Vec<u32>, Vec<u32>, Vec<u32>)> = (0..n.div_ceil(per))
                .into_par_iter()
                .map(|c| {
                    let rows = c * per..((c + 1) * per).min(n);
                    let (mut start, mut end, mut list) = (Vec::new(), Vec::new(), Vec::new());
                    find_rows(world, skin, rows, (&mut start, &mut end), &mut list);
                    (start, end, list)
                })
                .collect();
            for (start, end, list) in chunks {
                let base = self.list.len() as u32;
                self.start.extend(start.iter().map(|s| s + base));
                self.end.extend(end.iter().map(|s| s + base));
                self.list.extend_from_slice(&list);
            }
        } else {
            let rows = (&mut self.start, &mut self.end);
            find_rows(world, self.skin, 0..n, rows, &mut self.list);
        }
        self.start.push(self.list.len() as u32);
        self.reference.clear();
        self.reference
            .extend_from_slice(&world.particles().position);
        self.grid_references(world);
        self.builds += 1;
        self.index_walls(world);
    }

    /// Moves the reference of each particle of `moved` (active) to where
    /// it is now, and its slots in the list's grid of references and in the
    /// world's grid with it, without a build; adds the pairs that keep the
    /// list valid: with each other active particle whose reference lies
    /// within the sum of their radii and the skin. Every boundary piece it
    /// could touch within half a skin must already be in its wall row. The
    /// list then still holds every pair and piece that can touch before
    /// some particle moves half a skin from its reference, and no force
    /// changes by a bit (the pairs that do not touch add nothing, and the
    /// ones that do are summed in row order). A disc in flight above a
    /// pile, or shot up out of it, would otherwise force a build every few
    /// dozen steps.
    ///
    /// Returns false when a row has no room left for a pair, or a piece is
    /// missing: the list must then be built (which resets every reference).
    pub fn update(&mut self, world: &mut World, moved: &[u32]) -> bool {
        let Some(mut grid) = self.at_reference.take() else {
            return false;
        };
        let done = self.update_with(world, moved, &mut grid);
        self.at_reference = Some(grid);
        done
    }

    fn update_with(&mut self, world: &mut World, moved: &[u32], grid: &mut CellGrid) -> bool {
        if self.reference.len() != world.len() {
            return false;
        }
        let mut pieces = Vec::new();
        for &i in moved {
            let i = i as usize;
            let (x, r) = (world.position(i), world.particles().radius[i]);
            pieces.clear();
            world
                .scene()
                .pieces_within(x, r, 0.5 * self.skin, &mut pieces);
            let walls = pieces.iter().all(|k| self.wall_pieces(i).contains(k));
            if !walls || !self.add_pairs_of(grid, i, x, r) {
                return false;
            }
            self.reference[i] = x;
            if grid.contains(i) {
                grid.relocate(i, x);
            } else {
                // it was waiting outside at the last build
                grid.insert(i, x, r);
            }
            // other users of the world's grid (a reinjection's room check)
            // then find every particle within half a skin, as after a build
            world.move_to(i, x);
        }
        self.updates += moved.len() as u64;
        true
    }

    /// Adds to the list every pair of particle `i`, at `x` with radius `r`,
    /// with a particle whose reference is within the sum of their radii and
    /// the skin; false when a row has no room. `grid` holds the active
    /// particles at their references, in cells at least that reach wide,
    /// so the 3 × 3 block around `x` holds them all.
    fn add_pairs_of(&mut self, grid: &CellGrid, i: usize, x: DVec2, r: f64) -> bool {
        let mut room = true;
        grid.for_each_near(x, |s| {
            let reach = r + s.radius + self.skin;
            let j = s.id as usize;
            if room && j != i && grid.image(x - s.pos).length_squared() < reach * reach {
                room = self.insert(i.min(j), i.max(j) as u32);
            }
        });
        room
    }

    /// Puts `j` into row `i` at its place, ascending, unless it is there;
    /// false when the row is full.
    fn insert(&mut self, i: usize, j: u32) -> bool {
        let (begin, end) = (self.start[i] as usize, self.end[i] as usize);
        let Err(at) = self.list[begin..end].binary_search(&j) else {
            return true;
        };
        if end == self.start[i + 1] as usize {
            return false;
        }
        self.list.copy_within(begin + at..end, begin + at + 1);
        self.list[begin + at] = j;
        self.end[i] += 1;
        true
    }

    /// The pieces of particle `i`'s wall row, if it has one.
    fn wall_pieces(&self, i: usize) -> &[u32] {
        let w = &self.walls;
        match w.near.binary_search(&(i as u32)) {
            Ok(k) => self.wall_row(k).1,
            Err(_) => &[],
        }
    }

    /// How many times a particle's reference moved without a build
    /// ([`NeighborList::update`]).
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Makes a list read back from a checkpoint ready: one saved before rows
    /// had room ends each row at the next one's start, and the wall rows and
    /// the grid of references (not saved) are found from the references.
    pub fn restored(&mut self, world: &World) {
        if self.end.is_empty() {
            self.end = self.start.iter().skip(1).copied().collect();
        }
        self.grid_references(world);
        self.index_walls(world);
    }

    /// Puts the active particles into the grid of references, at them.
    fn grid_references(&mut self, world: &World) {
        let p = world.particles();
        let layout = *world.grid().layout();
        let grid = match &mut self.at_reference {
            Some(g) if *g.layout() == layout => {
                g.clear();
                g
            }
            _ => self.at_reference.insert(CellGrid::new(layout, p.len())),
        };
        for (i, x) in self.reference.iter().enumerate() {
            if p.state[i] == ParticleState::Active {
                grid.insert(i, *x, p.radius[i]);
            }
        }
    }

    /// Finds the particles near a boundary from the reference positions
    /// (after a build, or after a restore: these rows are not saved).
    pub fn index_walls(&mut self, world: &World) {
        let (p, scene) = (world.particles(), world.scene());
        let w = &mut self.walls;
        w.near.clear();
        w.start.clear();
        w.pieces.clear();
        if !scene.has_pieces() {
            return;
        }
        for i in 0..p.len().min(self.reference.len()) {
            if p.state[i] != ParticleState::Active {
                continue;
            }
            let begin = w.pieces.len();
            scene.pieces_within(
                self.reference[i],
                p.radius[i],
                0.5 * self.skin,
                &mut w.pieces,
            );
            if w.pieces.len() > begin {
                w.near.push(i as u32);
                w.start.push(begin as u32);
            }
        }
        w.start.push(w.pieces.len() as u32);
    }

    /// How many particles may touch a boundary piece before the next build.
    pub fn wall_rows(&self) -> usize {
        self.walls.near.len()
    }

    /// The first of them (an index for [`NeighborList::wall_row`]) that is
    /// particle `i` or after it.
    pub fn wall_rows_before(&self, i: usize) -> usize {
        self.walls.near.partition_point(|&k| (k as usize) < i)
    }

    /// The `k`-th of them (ascending) and the indices of the pieces it may
    /// touch, ascending.
    #[inline(always)]
    pub fn wall_row(&self, k: usize) -> (usize, &[u32]) {
        let w = &self.walls;
        (
            w.near[k] as usize,
            &w.pieces[w.start[k] as usize..w.start[k + 1] as usize],
        )
    }

    /// The number of rows: `N` once built, 0 before.
    #[inline(always)]
    pub fn rows(&self) -> usize {
        self.start.len().saturating_sub(1)
    }

    /// The positions at the last build.
    pub fn reference(&self) -> &[DVec2] {
        &self.reference
    }

    /// The neighbours `j > i` of particle `i`, ascending.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.list[self.start[i] as usize..self.end[i] as usize]
    }

    /// Heap memory of the list.
    pub fn heap_bytes(&self) -> usize {
        self.start.capacity() * 4
            + self.end.capacity() * 4
            + self.list.capacity() * 4
            + self.reference.capacity() * 16
            + (self.walls.near.capacity()
                + self.walls.start.capacity()
                + self.walls.pieces.capacity())
                * 4
            + self.at_reference.as_ref().map_or(0, CellGrid::heap_bytes)
    }

    /// Whether the list fits `n` particles (a restored list, before
    /// [`NeighborList::restored`]).
    pub fn fits(&self, n: usize) -> bool {
        let ends = if self.end.is_empty() {
            self.start.get(1..).unwrap_or_default()
        } else {
            &self.end
        };
        self.start.len() == n + 1
            && self.reference.len() == n
            && ends.len() == n
            && (0..n).all(|i| self.start[i] <= ends[i] && ends[i] <= self.start[i + 1])
            && self
                .start
                .last()
                .is_some_and(|&e| e as usize == self.list.len())
            && (0..n).all(|i| {
                let row = &self.list[self.start[i] as usize..ends[i] as usize];
                row.iter().all(|&j| (j as usize) < n)
            })
    }

    /// Number of pairs in the list.
    pub fn pairs(&self) -> usize {
        (0..self.rows()).map(|i| self.of(i).len()).sum()
    }
}
