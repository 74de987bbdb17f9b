//! The particle store: one array per property (structure of arrays), indexed
//! by particle id `0..N`. N never changes during a run.

use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Where a particle is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParticleState {
    /// Inside the system, in the grid, moved by the dynamics.
    Active,
    /// Left through the exit and could not be reinjected yet; outside the
    /// grid, not moved, retried by the dynamics every step (SPEC §2.4).
    Waiting,
}

/// All particles of one replica.
#[derive(Debug, Clone, Default)]
pub struct Particles {
    /// Centre positions.
    pub position: Vec<DVec2>,
    /// Velocities (molecular dynamics; zero in Monte Carlo).
    pub velocity: Vec<DVec2>,
    /// Diameters.
    pub diameter: Vec<f64>,
    /// Radii, `diameter / 2` (kept because the hot loops use radii).
    pub radius: Vec<f64>,
    /// Masses (proportional to area unless a group says otherwise).
    pub mass: Vec<f64>,
    /// The `[[particles]]` group each particle came from.
    pub group: Vec<u16>,
    /// The Tetris model's two counters (SPEC §2) in one number, since one of
    /// them is always zero: `n_no_hit = max(streak, 0)` (consecutive accepted
    /// moves), `n_hit = min(streak, 0)` (minus the consecutive rejected ones).
    /// Read them with [`Particles::n_no_hit`] and [`Particles::n_hit`].
    pub streak: Vec<i64>,
    /// Active or waiting.
    pub state: Vec<ParticleState>,
}

impl Particles {
    /// `N` particles with the given diameters, masses and groups, all at the
    /// origin and active; the placement then puts them somewhere.
    pub fn new(diameter: Vec<f64>, mass: Vec<f64>, group: Vec<u16>) -> Self {
        let n = diameter.len();
        assert_eq!(mass.len(), n, "one mass per particle");
        assert_eq!(group.len(), n, "one group per particle");
        Self {
            position: vec![DVec2::ZERO; n],
            velocity: vec![DVec2::ZERO; n],
            radius: diameter.iter().map(|d| 0.5 * d).collect(),
            diameter,
            mass,
            group,
            streak: vec![0; n],
            state: vec![ParticleState::Active; n],
        }
    }

    /// Number of particles, active or waiting.
    pub fn len(&self) -> usize {
        self.diameter.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.diameter.is_empty()
    }

    /// The largest diameter (0 when empty).
    pub fn max_diameter(&self) -> f64 {
        self.diameter.iter().copied().fold(0.0, f64::max)
    }

    /// `n_no_hit` of particle `i`: consecutive accepted moves, `>= 0`.
    #[inline(always)]
    pub fn n_no_hit(&self, i: usize) -> i64 {
        self.streak[i].max(0)
    }

    /// `n_hit` of particle `i`: minus the consecutive rejected moves, `<= 0`.
    #[inline(always)]
    pub fn n_hit(&self, i: usize) -> i64 {
        self.streak[i].min(0)
    }

    /// An accepted move: `n_no_hit += 1`, `n_hit = 0`.
    #[inline(always)]
    pub fn record_accepted(&mut self, i: usize) {
        self.record(i, true);
    }

    /// A rejected move: `n_hit -= 1`, `n_no_hit = 0`.
    #[inline(always)]
    pub fn record_rejected(&mut self, i: usize) {
        self.record(i, false);
    }

    /// The outcome of a trial move of particle `i`: an accepted one
    /// `n_no_hit += 1`, `n_hit = 0`; a rejected one `n_hit -= 1`,
    /// `n_no_hit = 0`; chosen without a branch on `accepted`.
    #[inline(always)]
    pub fn record(&mut self, i: usize, accepted: bool) {
        let s = self.streak[i];
        self.streak[i] = std::hint::select_unpredictable(accepted, s.max(0) + 1, s.min(0) - 1);
    }

    /// Asks for what a trial move of particle `i` reads of it: its
    /// position, radius and streak ([`crate::hint::prefetch`]).
    #[inline(always)]
    pub(crate) fn prefetch(&self, i: usize) {
        crate::hint::prefetch(&self.position, i);
        crate::hint::prefetch(&self.radius, i);
        crate::hint::prefetch(&self.streak, i);
    }

    /// Bytes of what trial moves read of the particles: the arrays
    /// [`Particles::prefetch`] asks for.
    pub(crate) fn trial_bytes(&self) -> usize {
        use std::mem::size_of_val;
        size_of_val(&self.position[..])
            + size_of_val(&self.radius[..])
            + size_of_val(&self.streak[..])
    }

    /// How many particles are active (inside the system).
    pub fn active_count(&self) -> usize {
        self.state
            .iter()
            .filter(|s| **s == ParticleState::Active)
            .count()
    }
}
