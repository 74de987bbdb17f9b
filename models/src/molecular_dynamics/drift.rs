//! The kicks and the drift of velocity Verlet, on this thread or split over
//! all threads (each particle on its own, so the same bits either way).

use discflow_core::grid::Periodic;
use discflow_core::{DVec2, ExitRule, ParticleState, Recycler, Scene};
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

/// What the drift found: the largest squared speed, whether some active
/// particle may be broken (a NaN speed or a position not finite), and who
/// moved more than half the skin.
///
/// The particle to blame is found only when something is wrong
/// ([`fastest`]): a loop that kept the fastest one's index waited on a
/// compare and a branch at every particle.
#[derive(Clone, Copy)]
pub(super) struct Drift {
    pub top_speed2: f64,
    /// Whether some active particle's squared speed or position is NaN or
    /// infinite.
    broken: bool,
    pub stale: Stale,
}

impl Drift {
    const NONE: Drift = Drift {
        top_speed2: 0.0,
        broken: false,
        stale: Stale::NONE,
    };

    /// Notes a particle at squared speed `s2` and position `x`.
    #[inline(always)]
    fn meet(&mut self, s2: f64, x: DVec2) {
        // a plain `maxsd`: a NaN speed is caught as broken
        self.top_speed2 = if s2 > self.top_speed2 {
            s2
        } else {
            self.top_speed2
        };
        // not finite when any term is NaN or infinite (`|`, not `||`: no
        // branch, and no chain of additions from particle to particle)
        self.broken |= !(s2 + x.x + x.y).is_finite();
    }

    /// Whether some active particle may be moving faster than `limit`, or
    /// be broken: then [`fastest`] says which.
    pub fn suspect(&self, limit: f64) -> bool {
        self.broken || self.top_speed2.sqrt() > limit
    }

    /// The result of two runs of particles, `self` before `later`: the
    /// same as one run over both.
    fn then(mut self, later: Drift) -> Drift {
        self.top_speed2 = self.top_speed2.max(later.top_speed2);
        self.broken |= later.broken;
        self.stale = self.stale.then(later.stale);
        self
    }
}

/// The fastest active particle (squared speed, index): the first of the
/// fastest, or the last with a NaN speed; `(0, 0)` when none moves.
pub(super) fn fastest(v: &[DVec2], state: &[ParticleState]) -> (f64, usize) {
    let mut out = (0.0, 0);
    for (i, (v, s)) in v.iter().zip(state).enumerate() {
        let s2 = v.length_squared();
        if *s == ParticleState::Active && (s2.is_nan() || s2 > out.0) {
            out = (s2, i);
        }
    }
    out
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
///
/// The space (open or periodic) and the exit are looked at once here, so
/// that the loop for the common kinds tests neither at each particle.
fn drift_run(
    c: &DriftContext,
    first: usize,
    x: &mut [DVec2],
    v: &mut [DVec2],
    leaving: &mut Vec<u32>,
) -> Drift {
    let open = |p: DVec2| p;
    match (c.scene.periodic(), &c.periodic, c.recycler.exit()) {
        (None, None, &ExitRule::Below(h)) => {
            drift_loop(c, first, x, v, leaving, open, open, |p| p.y < h)
        }
        (Some(bx), Some(p), ExitRule::Never) => {
            let p = *p;
            let wrap = |x: DVec2| bx.wrap(x);
            drift_loop(c, first, x, v, leaving, wrap, |d| p.image(d), |_| false)
        }
        _ => {
            let image = |d: DVec2| c.periodic.as_ref().map_or(d, |p| p.image(d));
            let wrap = |x: DVec2| c.scene.wrap(x);
            let left = |p: DVec2| c.recycler.has_left(p);
            drift_loop(c, first, x, v, leaving, wrap, image, left)
        }
    }
}

/// [`drift_run`] with the space's wrap and nearest image, and the exit.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn drift_loop(
    c: &DriftContext,
    first: usize,
    x: &mut [DVec2],
    v: &mut [DVec2],
    leaving: &mut Vec<u32>,
    wrap: impl Fn(DVec2) -> DVec2,
    image: impl Fn(DVec2) -> DVec2,
    has_left: impl Fn(DVec2) -> bool,
) -> Drift {
    let run = first..first + x.len();
    let (accel, state) = (&c.accel[run.clone()], &c.state[run.clone()]);
    // a list built for other particles (none yet) is stale from the start
    let complete = c.reference.len() == c.state.len();
    let reference = if complete { &c.reference[run] } else { accel };
    let mut out = Drift {
        stale: if complete { Stale::NONE } else { Stale::ALL },
        ..Drift::NONE
    };
    let (dt, half_dt, half_skin2) = (c.dt, 0.5 * c.dt, c.half_skin2);
    let others = accel.iter().zip(state).zip(reference);
    for (i, ((x, v), ((a, s), x0))) in (first..).zip(x.iter_mut().zip(v.iter_mut()).zip(others)) {
        if *s != ParticleState::Active {
            continue;
        }
        *v += *a * half_dt;
        *x = wrap(*x + *v * dt);
        out.meet(v.length_squared(), *x);
        if has_left(*x) {
            leaving.push(i as u32);
        }
        if image(*x - *x0).length_squared() > half_skin2 {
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

#[cfg(test)]
mod tests {
    use super::*;

    const A: ParticleState = ParticleState::Active;
    const W: ParticleState = ParticleState::Waiting;

    fn v(x: f64, y: f64) -> DVec2 {
        DVec2::new(x, y)
    }

    #[test]
    fn the_one_blamed_is_the_first_of_the_fastest_active_or_the_last_nan() {
        let speeds = [v(1.0, 0.0), v(0.0, 3.0), v(9.0, 9.0), v(3.0, 0.0)];
        assert_eq!(fastest(&speeds, &[A, A, W, A]), (9.0, 1));
        let nan = [v(1.0, 0.0), v(f64::NAN, 0.0), v(5.0, 0.0), v(0.0, f64::NAN)];
        let (s2, i) = fastest(&nan, &[A; 4]);
        assert!(s2.is_nan() && i == 3);
        assert_eq!(fastest(&[v(0.0, 0.0)], &[W]), (0.0, 0));
    }

    #[test]
    fn a_drift_is_suspect_when_too_fast_or_broken_and_only_then() {
        let seen = |parts: &[(f64, DVec2)]| {
            let mut d = Drift::NONE;
            for &(s2, x) in parts {
                d.meet(s2, x);
            }
            d
        };
        let fine = seen(&[(1.0, v(0.0, 5.0)), (4.0, v(-3.0, 2.0)), (0.25, v(1.0, 1.0))]);
        assert_eq!(fine.top_speed2, 4.0);
        assert!(!fine.suspect(2.0) && fine.suspect(1.9));
        for broken in [
            (f64::NAN, v(0.0, 0.0)),
            (1.0, v(f64::INFINITY, 0.0)),
            (1.0, v(0.0, f64::NEG_INFINITY)),
            (1.0, v(f64::NAN, 0.0)),
        ] {
            let d = seen(&[(1.0, v(0.0, 1.0)), broken, (0.5, v(2.0, 2.0))]);
            assert!(d.suspect(1e9), "{broken:?}");
            // two runs joined see what one run over both sees
            let joined = seen(&[(1.0, v(0.0, 1.0))]).then(seen(&[broken]));
            assert!(joined.suspect(1e9), "{broken:?}");
        }
        let joined = seen(&[(1.0, v(0.0, 1.0))]).then(seen(&[(9.0, v(0.0, 1.0))]));
        assert_eq!(joined.top_speed2, 9.0);
    }
}
