//! A Verlet neighbour list with a skin, built from the cell grid.

use discflow_core::{DVec2, ParticleState, World};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Pairs `(i, j)`, `i < j`, closer than `r_i + r_j + skin` at the last
/// build, stored per `i` (compressed rows). Valid while no particle has
/// moved more than half the skin since the build: then no pair outside the
/// list can touch.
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
    start: Vec<u32>,
    list: Vec<u32>,
    reference: Vec<DVec2>,
    builds: u64,
    /// Derived from `reference` ([`NeighborList::index_walls`]), not saved.
    #[serde(skip)]
    walls: WallRows,
}

/// Particles (or rows) per task when one replica's step is split over
/// threads: about 64 tasks, so that any pool stays busy, and never so few
/// particles that a task costs less than its scheduling. (Which particles
/// share a task never changes a result.)
pub(crate) fn per_task(n: usize) -> usize {
    (n / 64).clamp(64, 4096)
}

/// Appends the rows of `rows` to `start` (each row's start, relative to
/// `list`) and `list`.
fn find_rows(
    world: &World,
    skin: f64,
    rows: std::ops::Range<usize>,
    start: &mut Vec<u32>,
    list: &mut Vec<u32>,
) {
    let (p, grid) = (world.particles(), world.grid());
    // room for the particles of a 3 x 3 block
    let block = 9 * grid.cell_capacity();
    let mut end = list.len();
    for i in rows {
        start.push(end as u32);
        if p.state[i] != ParticleState::Active {
            continue;
        }
        if list.len() < end + block {
            // doubling: a handful of fills a build, not one a row
            list.resize((end + block).max(2 * list.len()), 0);
        }
        let (xi, ri, begin) = (p.position[i], p.radius[i], end);
        end += grid.ids_within(xi, ri, skin, i, &mut list[end..end + block]);
        // ascending j: the order a row's forces are summed in
        list[begin..end].sort_unstable();
    }
    list.truncate(end);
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
        self.list.clear();
        self.start.reserve(n + 1);
        if parallel {
            let (skin, world) = (self.skin, &*world);
            let per = per_task(n);
            let chunks: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(per))
                .into_par_iter()
                .map(|c| {
                    let rows = c * per..((c + 1) * per).min(n);
                    let (mut start, mut list) = (Vec::new(), Vec::new());
                    find_rows(world, skin, rows, &mut start, &mut list);
                    (start, list)
                })
                .collect();
            for (start, list) in chunks {
                let base = self.list.len() as u32;
                self.start.extend(start.iter().map(|s| s + base));
                self.list.extend_from_slice(&list);
            }
        } else {
            find_rows(world, self.skin, 0..n, &mut self.start, &mut self.list);
        }
        self.start.push(self.list.len() as u32);
        self.reference.clear();
        self.reference
            .extend_from_slice(&world.particles().position);
        self.builds += 1;
        self.index_walls(world);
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

    /// The neighbours `j > i` of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Heap memory of the list.
    pub fn heap_bytes(&self) -> usize {
        self.start.capacity() * 4
            + self.list.capacity() * 4
            + self.reference.capacity() * 16
            + (self.walls.near.capacity()
                + self.walls.start.capacity()
                + self.walls.pieces.capacity())
                * 4
    }

    /// Whether the list fits `n` particles (a restored list).
    pub fn fits(&self, n: usize) -> bool {
        self.start.len() == n + 1
            && self.reference.len() == n
            && self.start.windows(2).all(|w| w[0] <= w[1])
            && self
                .start
                .last()
                .is_some_and(|&e| e as usize == self.list.len())
            && self.list.iter().all(|&j| (j as usize) < n)
    }

    /// Number of pairs in the list.
    pub fn pairs(&self) -> usize {
        self.list.len()
    }
}
