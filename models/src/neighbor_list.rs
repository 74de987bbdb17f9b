//! A Verlet neighbour list with a skin, built from the cell grid.

use discflow_core::{DVec2, ParticleState, World};
use serde::{Deserialize, Serialize};

/// Pairs `(i, j)`, `i < j`, closer than `r_i + r_j + skin` at the last
/// build, stored per `i` (compressed rows). Valid while no particle has
/// moved more than half the skin since the build: then no pair outside the
/// list can touch.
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
    /// The grid's cells must be at least `d_max + skin` wide.
    pub fn build(&mut self, world: &mut World) {
        world.rebuild_grid();
        let p = world.particles();
        let n = p.len();
        self.start.clear();
        self.list.clear();
        self.start.reserve(n + 1);
        let grid = world.grid();
        // room for every particle of a 3 x 3 block, so that the candidates
        // are written without a branch and kept by advancing the end
        let block = 9 * grid.cell_capacity();
        let mut end = 0;
        for i in 0..n {
            self.start.push(end as u32);
            if p.state[i] != ParticleState::Active {
                continue;
            }
            if self.list.len() < end + block {
                self.list.resize(end + block, 0);
            }
            let (xi, ri) = (p.position[i], p.radius[i]);
            let (list, skin, begin) = (&mut self.list, self.skin, end);
            grid.for_each_near(xi, |s| {
                let reach = ri + s.radius + skin;
                let near = grid.image(xi - s.pos).length_squared() < reach * reach;
                list[end] = s.id;
                end += (near & (s.id as usize > i)) as usize;
            });
            // ascending j: memory order when the forces are accumulated
            self.list[begin..end].sort_unstable();
        }
        self.list.truncate(end);
        self.start.push(self.list.len() as u32);
        self.reference.clear();
        self.reference.extend_from_slice(&p.position);
        self.builds += 1;
        self.index_walls(world);
    }

    /// Finds the particles near a boundary from the reference positions
    /// (after a build, or after a restore: the rows are not saved).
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

    /// Calls `f(i, pieces)` for every particle `i` that may touch a
    /// boundary piece before the next build, ascending, with the indices of
    /// those pieces.
    #[inline]
    pub fn for_each_near_wall(&self, mut f: impl FnMut(usize, &[u32])) {
        let w = &self.walls;
        for (k, &i) in w.near.iter().enumerate() {
            f(
                i as usize,
                &w.pieces[w.start[k] as usize..w.start[k + 1] as usize],
            );
        }
    }

    /// Whether some active particle has moved more than half the skin.
    pub fn stale(&self, world: &World) -> bool {
        let p = world.particles();
        if self.reference.len() != p.len() {
            return true;
        }
        let limit = 0.25 * self.skin * self.skin;
        let grid = world.grid();
        p.position
            .iter()
            .zip(&self.reference)
            .zip(&p.state)
            .any(|((x, x0), s)| {
                *s == ParticleState::Active && grid.image(*x - *x0).length_squared() > limit
            })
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
