//! The kicks and the drift of velocity Verlet, on this thread or split over
//! all threads (each particle on its own, so the same bits either way).

use discflow_core::grid::Periodic;
use discflow_core::{DVec2, ParticleState, Recycler, Scene};
use rayon::prelude::*;

use crate::neighbor_list::per_task;

/// What the drift reads besides the particles it moves.
pub(super) struct DriftContext<'a> {
    pub dt: f64,
    pub accel: &'a [DVec2],
    pub state: &'a [ParticleState],
    /// Positions at the last Verlet build.
    pub reference: &'a [DVec2],
    pub half_skin2: f64,
    pub scene: &'a Scene,
    pub periodic: Option<Periodic>,
    pub recycler: &'a Recycler,
}

/// What the drift found: the fastest particle (squared speed, index; a
/// NaN speed wins) and who moved more than half the skin.
#[derive(Clone, Copy)]
pub(super) struct Drift {
    pub fastest: (f64, usize),
    pub stale: Stale,
}

impl Drift {
    const NONE: Drift = Drift {
        fastest: (0.0, 0),
        stale: Stale::NONE,
    };

    /// Notes particle `i` at squared speed `s2`, met after those before.
    #[inline(always)]
    fn meet(&mut self, s2: f64, i: usize) {
        if s2.is_nan() || s2 > self.fastest.0 {
            self.fastest = (s2, i);
        }
    }

    /// The result of two runs of particles, `self` before `later`: the
    /// same as one run over both.
    fn then(mut self, later: Drift) -> Drift {
        self.meet(later.fastest.0, later.fastest.1);
        self.stale = self.stale.then(later.stale);
        self
    }
}

/// The particles that moved more than half the skin from their reference
/// positions: how many, and the first few, ascending.
#[derive(Clone, Copy)]
pub(super) struct Stale {
    count: usize,
    first: [u32; Stale::KEPT],
}

impl Stale {
    /// More than this many and the list is built again whatever they are.
    const KEPT: usize = 16;
    const NONE: Stale = Stale {
        count: 0,
        first: [0; Stale::KEPT],
    };
    /// Every particle: the list was built for other particles (none yet).
    const ALL: Stale = Stale {
        count: usize::MAX,
        first: [0; Stale::KEPT],
    };

    #[inline(always)]
    fn note(&mut self, i: usize) {
        if self.count < Self::KEPT {
            self.first[self.count] = i as u32;
        }
        self.count = self.count.saturating_add(1);
    }

    /// `self` and then `later`: the same as one run over both.
    fn then(mut self, later: Stale) -> Stale {
        for &i in &later.first[..later.count.min(Self::KEPT)] {
            self.note(i as usize);
        }
        // the ones `later` counted but did not keep
        self.count = self
            .count
            .saturating_add(later.count.saturating_sub(Self::KEPT));
        self
    }

    /// Each of them, ascending, when they are few (none when no particle
    /// moved that far).
    pub fn few(&self) -> Option<&[u32]> {
        (self.count <= Self::KEPT).then(|| &self.first[..self.count])
    }
}

/// Half kick and drift of the particles `first, first + 1, …` (`x`, `v`),
/// noting in `leaving` who crossed the exit, ascending.
fn drift_run(
    c: &DriftContext,
    first: usize,
    x: &mut [DVec2],
    v: &mut [DVec2],
    leaving: &mut Vec<u32>,
) -> Drift {
    let image = |d: DVec2| c.periodic.as_ref().map_or(d, |p| p.image(d));
    let run = first..first + x.len();
    let (accel, state) = (&c.accel[run.clone()], &c.state[run.clone()]);
    // a list built for other particles (none yet) is stale from the start
    let complete = c.reference.len() == c.state.len();
    let reference = if complete { &c.reference[run] } else { accel };
    let mut out = Drift {
        stale: if complete { Stale::NONE } else { Stale::ALL },
        ..Drift::NONE
    };
    let others = accel.iter().zip(state).zip(reference);
    for (i, ((x, v), ((a, s), x0))) in (first..).zip(x.iter_mut().zip(v.iter_mut()).zip(others)) {
        if *s != ParticleState::Active {
            continue;
        }
        *v += *a * (0.5 * c.dt);
        *x = c.scene.wrap(*x + *v * c.dt);
        out.meet(v.length_squared(), i);
        if c.recycler.has_left(*x) {
            leaving.push(i as u32);
        }
        if image(*x - *x0).length_squared() > c.half_skin2 {
            out.stale.note(i);
        }
    }
    out
}

/// The first half kick and the drift of every active particle.
pub(super) fn kick_and_drift(
    c: &DriftContext,
    x: &mut [DVec2],
    v: &mut [DVec2],
    leaving: &mut Vec<u32>,
    parallel: bool,
) -> Drift {
    leaving.clear();
    if !parallel {
        return drift_run(c, 0, x, v, leaving);
    }
    let per = per_task(x.len());
    let runs: Vec<(Drift, Vec<u32>)> = x
        .par_chunks_mut(per)
        .zip(v.par_chunks_mut(per))
        .enumerate()
        .map(|(t, (x, v))| {
            let mut left = Vec::new();
            (drift_run(c, t * per, x, v, &mut left), left)
        })
        .collect();
    let mut all = Drift::NONE;
    for (d, left) in runs {
        all = all.then(d);
        leaving.extend(left);
    }
    all
}

/// The second half kick of every active particle.
pub(super) fn kick(
    v: &mut [DVec2],
    accel: &[DVec2],
    state: &[ParticleState],
    dt: f64,
    parallel: bool,
) {
    let one = |(v, (a, s)): (&mut DVec2, (&DVec2, &ParticleState))| {
        if *s == ParticleState::Active {
            *v += *a * (0.5 * dt);
        }
    };
    if parallel {
        v.par_iter_mut()
            .zip(accel.par_iter().zip(state))
            .for_each(one);
    } else {
        v.iter_mut().zip(accel.iter().zip(state)).for_each(one);
    }
}
