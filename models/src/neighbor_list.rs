//! A Verlet neighbour list with a skin, built from the cell grid.

use discflow_core::{DVec2, ParticleState, World};
use serde::{Deserialize, Serialize};

/// Pairs `(i, j)`, `i < j`, closer than `r_i + r_j + skin` at the last
/// build, stored per `i` (compressed rows). Valid while no particle has
/// moved more than half the skin since the build: then no pair outside the
/// list can touch.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct NeighborList {
    skin: f64,
    start: Vec<u32>,
    list: Vec<u32>,
    reference: Vec<DVec2>,
    builds: u64,
}

impl NeighborList {
    /// An empty list with the given skin.
    pub fn new(skin: f64) -> Self {
        Self {
            skin,
            ..Default::default()
        }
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
        for i in 0..n {
            self.start.push(self.list.len() as u32);
            if p.state[i] != ParticleState::Active {
                continue;
            }
            let (xi, ri) = (p.position[i], p.radius[i]);
            let list = &mut self.list;
            let skin = self.skin;
            grid.for_each_near(xi, |s| {
                if s.id as usize > i {
                    let reach = ri + s.radius + skin;
                    if grid.image(xi - s.pos).length_squared() < reach * reach {
                        list.push(s.id);
                    }
                }
            });
            // ascending j: memory order when the forces are accumulated
            let begin = self.start[i] as usize;
            self.list[begin..].sort_unstable();
        }
        self.start.push(self.list.len() as u32);
        self.reference.clear();
        self.reference.extend_from_slice(&p.position);
        self.builds += 1;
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

    /// The neighbours `j > i` of particle `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.list[self.start[i] as usize..self.start[i + 1] as usize]
    }

    /// Heap memory of the list.
    pub fn heap_bytes(&self) -> usize {
        self.start.capacity() * 4 + self.list.capacity() * 4 + self.reference.capacity() * 16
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
