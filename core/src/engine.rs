//! The loop that runs one replica: warm-up, then measurement.
//!
//! ```text
//! setup dynamics
//! repeat warmup steps:   dynamics.step
//! setup observers
//! repeat measure steps:  dynamics.step → count egress, track clogging
//!                        → each observer: on_event(each event);
//!                          observe(world) when its trigger fires
//! finish observers → RunOutcome
//! ```

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::checkpoint::{Checkpoint, ParticleSnapshot, RunState};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::event::Events;
use crate::invariants::{self, Expectations};
use crate::observer::{self, Observer, Scheduled};
use crate::perturbation::Perturbation;
use crate::recycler::Recycler;
use crate::rng::SimRng;
use crate::world::World;

/// Which part of the run a step belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Phase {
    /// Before measuring: reaching the steady state.
    Warmup,
    /// The measurement window.
    Measure,
}

/// Where the run is, as seen by observers.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Which window.
    pub phase: Phase,
    /// Steps done in this window, this one included (1-based).
    pub step: u64,
    /// Model time since the window started, after this step.
    pub time: f64,
}

/// How long to run and what counts as clogged.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPlan {
    /// Warm-up steps.
    pub warmup: u64,
    /// Measured steps.
    pub measure: u64,
    /// Model time of one step.
    pub step_time: f64,
    /// A measured stretch of more than this many steps without egress
    /// marks the run clogged (SPEC §2); `None`: never.
    pub clog_steps: Option<u64>,
    /// Stop the run as soon as it is known to be clogged.
    pub stop_when_clogged: bool,
    /// `[unclog]`: more than this many measured steps without egress (or
    /// since the last perturbation) run the engine's perturbation.
    pub unclog_steps: Option<u64>,
    /// `[unclog] max`: end the window after this many perturbations.
    pub max_unclogs: Option<u64>,
}

/// What a finished run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Particles that left during the measurement window.
    pub egress: u64,
    /// Steps measured (less than planned when stopped early).
    pub steps: u64,
    /// Model time measured.
    pub time: f64,
    /// The longest stretch of measured steps without egress, counting
    /// stretches that touch the start or the end of the window.
    pub longest_gap: u64,
    /// Whether `longest_gap` exceeds the clog threshold.
    pub clogged: bool,
    /// Whether the run stopped before the end of the window (clogged, or
    /// `[unclog] max` reached).
    pub stopped_early: bool,
    /// Perturbations run (`[unclog]`).
    pub unclogs: u64,
    /// Each observer's result, in scenario order, keyed as
    /// [`observer::keys`] says (its type name, `Name_2` for a second one).
    pub observers: Vec<(String, serde_json::Value)>,
}

impl RunOutcome {
    /// Egress per unit model time.
    pub fn flow_rate(&self) -> f64 {
        if self.time > 0.0 {
            self.egress as f64 / self.time
        } else {
            0.0
        }
    }
}

/// How often (in steps) the engine reports progress and checks for a stop request.
pub const PROGRESS_EVERY: u64 = 1024;

/// Reports progress every [`PROGRESS_EVERY`] steps and checks for a stop request.
struct Ticker<'a> {
    pending: u64,
    progress: &'a mut dyn FnMut(u64),
    stop: Option<&'a AtomicBool>,
}

impl Ticker<'_> {
    /// Counts a step; whether a stop was requested (checked every
    /// [`PROGRESS_EVERY`] steps).
    fn tick(&mut self) -> bool {
        self.pending += 1;
        if self.pending == PROGRESS_EVERY {
            self.flush(0);
            return self.stop.is_some_and(|s| s.load(Ordering::Relaxed));
        }
        false
    }

    /// Reports what is pending, plus `skipped` steps that will not run.
    fn flush(&mut self, skipped: u64) {
        (self.progress)(self.pending + skipped);
        self.pending = 0;
    }
}

/// Receives the checkpoints of a run.
pub type CheckpointSink<'a> = &'a mut dyn FnMut(&Checkpoint) -> Result<()>;

/// What a caller asks of a run besides its plan: progress, stopping,
/// checkpoints and invariant checks. [`RunControl::default`] asks nothing.
#[derive(Default)]
pub struct RunControl<'a> {
    /// Told how many steps were done, every [`PROGRESS_EVERY`] steps and at
    /// the end of each window.
    pub progress: Option<&'a mut dyn FnMut(u64)>,
    /// When set, the run stops at the next progress report: it hands a
    /// checkpoint to `on_checkpoint` (if any) and returns
    /// [`Error::Interrupted`].
    pub stop: Option<&'a AtomicBool>,
    /// Hand a checkpoint to `on_checkpoint` every this many steps, counted
    /// from the start of the warm-up.
    pub checkpoint_every: Option<u64>,
    /// Receives the checkpoints.
    pub on_checkpoint: Option<CheckpointSink<'a>>,
    /// Check the world's invariants ([`invariants::check`]) every this many
    /// steps; a violation ends the run with [`Error::Run`]. The checks
    /// include overlaps when the dynamics are hard-core
    /// ([`Dynamics::hard_core`]).
    pub check_every: Option<u64>,
}

/// Runs one replica.
pub struct Engine {
    /// The world being simulated.
    pub world: World,
    dynamics: Box<dyn Dynamics>,
    rng: SimRng,
    observers: Vec<Scheduled>,
    events: Events,
    ready: bool,
    state: RunState,
    count: usize,
    /// `[unclog]`: the perturbation, and the exit it must respect.
    unclog: Option<(Box<dyn Perturbation>, Recycler)>,
}

impl Engine {
    /// An engine for a placed world; `rng` is the dynamics' random stream.
    pub fn new(
        world: World,
        dynamics: Box<dyn Dynamics>,
        rng: SimRng,
        observers: Vec<Scheduled>,
    ) -> Self {
        let count = world.len();
        Self {
            world,
            dynamics,
            rng,
            observers,
            events: Events::default(),
            ready: false,
            state: RunState::default(),
            count,
            unclog: None,
        }
    }

    /// The engine with a perturbation that breaks clogs (`[unclog]`; when
    /// it runs is the plan's `unclog_steps`), respecting `recycler`'s exit.
    pub fn with_unclog(mut self, perturbation: Box<dyn Perturbation>, recycler: Recycler) -> Self {
        self.unclog = Some((perturbation, recycler));
        self
    }

    fn setup(&mut self) -> Result<()> {
        if !self.ready {
            self.dynamics.setup(&mut self.world, &mut self.rng)?;
            self.ready = true;
        }
        Ok(())
    }

    /// Heap memory of the world and the dynamics.
    pub fn heap_bytes(&self) -> usize {
        self.world.heap_bytes() + self.dynamics.heap_bytes()
    }

    /// Advances `n` steps without measuring (for tools and benchmarks).
    pub fn advance(&mut self, n: u64) -> Result<()> {
        self.setup()?;
        for _ in 0..n {
            self.events.clear();
            self.dynamics
                .step(&mut self.world, &mut self.rng, &mut self.events)?;
        }
        Ok(())
    }

    /// Advances one step and returns its events (for tools and tests).
    pub fn step_once(&mut self) -> Result<&[crate::event::Event]> {
        self.setup()?;
        self.events.clear();
        self.dynamics
            .step(&mut self.world, &mut self.rng, &mut self.events)?;
        Ok(self.events.as_slice())
    }

    /// Runs the plan. `progress` is told how many steps were done, every
    /// [`PROGRESS_EVERY`] steps and at the end of each window; `stop`, when
    /// set, ends the run with [`Error::Interrupted`] at the next such point.
    pub fn run(
        &mut self,
        plan: &RunPlan,
        progress: &mut dyn FnMut(u64),
        stop: Option<&AtomicBool>,
    ) -> Result<RunOutcome> {
        self.run_with(
            plan,
            RunControl {
                progress: Some(progress),
                stop,
                ..RunControl::default()
            },
        )
    }

    /// The observers, in scenario order (to tell them where files go).
    pub fn observers_mut(&mut self) -> impl Iterator<Item = &mut Box<dyn Observer>> {
        self.observers.iter_mut().map(|s| &mut s.observer)
    }

    /// Where the run is.
    pub fn run_state(&self) -> RunState {
        self.state
    }

    /// The full state now, between two steps.
    pub fn checkpoint(&self) -> Result<Checkpoint> {
        let observers = if self.state.phase == Phase::Measure {
            self.observers
                .iter()
                .map(|o| o.observer.save_state())
                .collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        Ok(Checkpoint {
            run: self.state,
            rng: self.rng.clone(),
            particles: ParticleSnapshot::of(self.world.particles()),
            dynamics: self.dynamics.save_state()?,
            observers,
        })
    }

    /// Continues from `checkpoint`, taken from an engine built the same way
    /// (same scenario, same seed). The next [`Engine::run_with`] carries on
    /// where that run stopped.
    pub fn restore(&mut self, checkpoint: Checkpoint, plan: &RunPlan) -> Result<()> {
        let bad = |message: String| {
            crate::checkpoint::mismatch(format!("it does not fit this scenario: {message}"))
        };
        let cp = checkpoint;
        let n = self.world.len();
        let s = &cp.particles;
        if [
            s.position.len(),
            s.velocity.len(),
            s.streak.len(),
            s.state.len(),
        ]
        .iter()
        .any(|&k| k != n)
        {
            return Err(bad(format!(
                "it holds {} particles, the scenario has {n}",
                s.position.len()
            )));
        }
        let limit = match cp.run.phase {
            Phase::Warmup => plan.warmup,
            Phase::Measure => plan.measure,
        };
        if cp.run.done > limit {
            return Err(bad(format!(
                "it is {} steps into a window of {limit}",
                cp.run.done
            )));
        }
        let expected = if cp.run.phase == Phase::Measure {
            self.observers.len()
        } else {
            0
        };
        if cp.observers.len() != expected {
            return Err(bad(format!(
                "it holds {} observers' states, the scenario has {expected}",
                cp.observers.len()
            )));
        }
        {
            let p = self.world.particles_mut();
            p.position.clone_from(&s.position);
            p.velocity.clone_from(&s.velocity);
            p.streak.clone_from(&s.streak);
            p.state.clone_from(&s.state);
        }
        self.world.rebuild_grid();
        self.ready = false;
        self.setup()?;
        self.dynamics.restore_state(&self.world, cp.dynamics)?;
        if cp.run.phase == Phase::Measure {
            for (o, state) in self.observers.iter_mut().zip(cp.observers) {
                o.observer.setup(&self.world, plan)?;
                o.observer.restore_state(state)?;
            }
        }
        self.rng = cp.rng;
        self.state = cp.run;
        Ok(())
    }

    /// After step `global` (counted from the start of the warm-up):
    /// invariant checks, checkpoints, a stop request.
    fn after_step(
        &mut self,
        global: u64,
        total: u64,
        ticker: &mut Ticker<'_>,
        ctl: &mut RunControl<'_>,
    ) -> Result<()> {
        if ctl.check_every.is_some_and(|k| global.is_multiple_of(k)) {
            invariants::check(
                &self.world,
                Expectations {
                    hard_core: self.dynamics.hard_core(),
                    count: self.count,
                },
            )
            .map_err(|v| Error::Run {
                step: global,
                message: format!("invariant broken: {v}"),
            })?;
        }
        let stop = ticker.tick();
        let due = ctl
            .checkpoint_every
            .is_some_and(|k| global.is_multiple_of(k))
            && global < total;
        if (stop || due)
            && let Some(sink) = ctl.on_checkpoint.as_mut()
        {
            let cp = self.checkpoint()?;
            sink(&cp)?;
        }
        if stop {
            ticker.flush(0);
            return Err(Error::Interrupted);
        }
        Ok(())
    }

    /// Runs (or continues, after [`Engine::restore`]) the plan under `ctl`.
    pub fn run_with(&mut self, plan: &RunPlan, mut ctl: RunControl<'_>) -> Result<RunOutcome> {
        self.setup()?;
        let mut no_progress = |_: u64| {};
        // the ticker owns progress and stop; the step loop consults the rest
        let mut ticker = Ticker {
            pending: 0,
            progress: ctl.progress.take().unwrap_or(&mut no_progress),
            stop: ctl.stop.take(),
        };
        ctl.checkpoint_every = ctl.checkpoint_every.filter(|k| *k > 0);
        ctl.check_every = ctl.check_every.filter(|k| *k > 0);
        if self.state.phase == Phase::Warmup {
            self.warm_up(plan, &mut ticker, &mut ctl)?;
        }
        let stopped_early = self.measure(plan, &mut ticker, &mut ctl)?;
        self.outcome(plan, stopped_early)
    }

    /// The rest of the warm-up, then the observers' setup.
    fn warm_up(
        &mut self,
        plan: &RunPlan,
        ticker: &mut Ticker<'_>,
        ctl: &mut RunControl<'_>,
    ) -> Result<()> {
        let total = plan.warmup + plan.measure;
        while self.state.done < plan.warmup {
            self.events.clear();
            self.dynamics
                .step(&mut self.world, &mut self.rng, &mut self.events)?;
            self.state.done += 1;
            self.after_step(self.state.done, total, ticker, ctl)?;
        }
        ticker.flush(0);
        for o in &mut self.observers {
            o.observer.setup(&self.world, plan)?;
        }
        self.state = RunState {
            phase: Phase::Measure,
            ..RunState::default()
        };
        Ok(())
    }

    /// The rest of the measurement window; whether it stopped early
    /// (clogged, with `stop_when_clogged`).
    fn measure(
        &mut self,
        plan: &RunPlan,
        ticker: &mut Ticker<'_>,
        ctl: &mut RunControl<'_>,
    ) -> Result<bool> {
        let total = plan.warmup + plan.measure;
        while self.state.done < plan.measure {
            self.events.clear();
            self.dynamics
                .step(&mut self.world, &mut self.rng, &mut self.events)?;
            let st = &mut self.state;
            st.done += 1;
            let steps = st.done;
            let info = StepInfo {
                phase: Phase::Measure,
                step: steps,
                time: steps as f64 * plan.step_time,
            };
            let left = self.events.egress_count();
            let mut stopped_early = false;
            if left > 0 {
                st.egress += left;
                st.longest_gap = st.longest_gap.max(steps - st.last_egress - 1);
                st.last_egress = steps;
            } else if plan.stop_when_clogged
                && plan.clog_steps.is_some_and(|c| steps - st.last_egress > c)
            {
                stopped_early = true;
            }
            for o in &mut self.observers {
                for e in self.events.as_slice() {
                    o.observer.on_event(e, &info);
                }
                if o.trigger.fires(steps) {
                    o.observer.observe(&self.world, &info);
                }
            }
            stopped_early |= self.unclog_if_clogged(plan, steps)?;
            if stopped_early {
                ticker.tick();
                ticker.flush(plan.measure - steps);
                return Ok(true);
            }
            self.after_step(plan.warmup + steps, total, ticker, ctl)?;
        }
        ticker.flush(0);
        Ok(false)
    }

    /// Runs the perturbation after `steps` when the flow has stopped for
    /// more than `plan.unclog_steps`; whether `plan.max_unclogs` is reached.
    fn unclog_if_clogged(&mut self, plan: &RunPlan, steps: u64) -> Result<bool> {
        let (Some(after), Some((perturbation, recycler))) = (plan.unclog_steps, &mut self.unclog)
        else {
            return Ok(false);
        };
        let st = &mut self.state;
        if steps - st.last_egress.max(st.last_unclog) <= after {
            return Ok(false);
        }
        perturbation.perturb(&mut self.world, &mut self.rng, recycler)?;
        st.unclogs += 1;
        st.last_unclog = steps;
        Ok(plan.max_unclogs.is_some_and(|m| st.unclogs >= m))
    }

    /// The counts and the observers' results of a finished window.
    fn outcome(&mut self, plan: &RunPlan, stopped_early: bool) -> Result<RunOutcome> {
        let st = self.state;
        let steps = st.done;
        let longest_gap = st.longest_gap.max(steps - st.last_egress);
        let clogged = plan.clog_steps.is_some_and(|c| longest_gap > c);
        let keys = observer::keys(self.observers.iter().map(|o| o.observer.typetag_name()));
        let mut results = Vec::with_capacity(self.observers.len());
        for (o, key) in self.observers.iter_mut().zip(keys) {
            let value = o.observer.finish(&self.world, plan)?;
            results.push((key, value));
        }
        Ok(RunOutcome {
            egress: st.egress,
            steps,
            time: steps as f64 * plan.step_time,
            longest_gap,
            clogged,
            stopped_early,
            unclogs: st.unclogs,
            observers: results,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::boundary::Boundary;
    use crate::event::Event;
    use crate::geometry::{Primitive, Surface};
    use crate::particles::Particles;
    use crate::scene::Scene;
    use crate::trigger::Trigger;
    use glam::DVec2;
    use serde::{Deserialize, Serialize};
    use std::sync::Arc;

    #[derive(Debug, Clone, Serialize, Deserialize)]
    struct Floor;

    #[typetag::serde]
    impl Boundary for Floor {
        fn surface(&self, p: DVec2) -> Surface {
            self.primitives().unwrap()[0].surface(p)
        }
        fn primitives(&self) -> Option<Vec<Primitive>> {
            Some(vec![Primitive::segment(
                DVec2::new(-5.0, 0.0),
                DVec2::new(5.0, 0.0),
            )])
        }
    }

    /// Dynamics that report egress at scripted steps (counted from the start
    /// of the run, warm-up included), and nothing else.
    struct Scripted {
        step: u64,
        egress_at: Vec<u64>,
    }

    impl Dynamics for Scripted {
        fn step(&mut self, _w: &mut World, _r: &mut SimRng, events: &mut Events) -> Result<()> {
            self.step += 1;
            for _ in self.egress_at.iter().filter(|s| **s == self.step) {
                events.push(Event::Egress {
                    particle: 0,
                    position: DVec2::ZERO,
                });
            }
            Ok(())
        }
    }

    /// Counts the calls it gets.
    #[derive(Debug, Clone, Default, Serialize, Deserialize)]
    struct Counter {
        #[serde(skip)]
        observed: Vec<u64>,
        #[serde(skip)]
        events: u64,
    }

    #[typetag::serde]
    impl Observer for Counter {
        fn on_event(&mut self, _event: &Event, _info: &StepInfo) {
            self.events += 1;
        }
        fn observe(&mut self, _world: &World, info: &StepInfo) {
            self.observed.push(info.step);
        }
        fn finish(&mut self, _world: &World, _plan: &RunPlan) -> Result<serde_json::Value> {
            Ok(serde_json::json!({ "observed": self.observed, "events": self.events }))
        }
    }

    fn engine(egress_at: Vec<u64>, observers: Vec<Scheduled>) -> Engine {
        let scene = Scene::new(vec![Box::new(Floor)], 1.0, 1.0, 1.0).unwrap();
        let world = World::new(
            Arc::new(scene),
            Particles::new(vec![1.0], vec![1.0], vec![0]),
        );
        let dynamics = Box::new(Scripted { step: 0, egress_at });
        Engine::new(world, dynamics, crate::rng::stream(1, 1), observers)
    }

    fn run(egress_at: Vec<u64>, measure: u64, clog: u64, stop: bool) -> RunOutcome {
        let mut engine = engine(egress_at, Vec::new());
        let plan = RunPlan {
            warmup: 10,
            measure,
            step_time: 1.0,
            clog_steps: Some(clog),
            stop_when_clogged: stop,
            unclog_steps: None,
            max_unclogs: None,
        };
        engine.run(&plan, &mut |_| {}, None).unwrap()
    }

    #[test]
    fn triggers_schedule_observe_and_every_observer_sees_every_event() {
        let scheduled = |trigger| Scheduled {
            observer: Box::new(Counter::default()),
            trigger,
        };
        let observers = vec![
            scheduled(Trigger::EVERY_STEP),
            scheduled(Trigger::every(7)),
            scheduled(Trigger::NEVER),
        ];
        // egress at run steps 12 and 30: measured steps 2 and 20
        let mut e = engine(vec![12, 30], observers);
        let plan = RunPlan {
            warmup: 10,
            measure: 30,
            step_time: 1.0,
            clog_steps: None,
            stop_when_clogged: false,
            unclog_steps: None,
            max_unclogs: None,
        };
        let o = e.run(&plan, &mut |_| {}, None).unwrap();
        let keys: Vec<&str> = o.observers.iter().map(|(k, _)| k.as_str()).collect();
        assert_eq!(keys, ["Counter", "Counter_2", "Counter_3"]);
        let observed = |k: usize| o.observers[k].1["observed"].as_array().unwrap().len();
        assert_eq!(observed(0), 30);
        assert_eq!(
            o.observers[1].1["observed"],
            serde_json::json!([7, 14, 21, 28])
        );
        assert_eq!(observed(2), 0);
        for (_, r) in &o.observers {
            assert_eq!(r["events"], 2, "events are delivered whatever the trigger");
        }
    }

    /// Counts its calls.
    #[derive(Debug, Clone, Default, Serialize, Deserialize)]
    struct Poke {
        #[serde(skip)]
        calls: std::sync::Arc<std::sync::Mutex<Vec<u64>>>,
    }

    #[typetag::serde]
    impl Perturbation for Poke {
        fn perturb(&mut self, _w: &mut World, _r: &mut SimRng, _e: &Recycler) -> Result<()> {
            let mut calls = self.calls.lock().unwrap();
            let n = calls.len() as u64;
            calls.push(n);
            Ok(())
        }
    }

    #[test]
    fn unclogging_perturbs_after_each_quiet_stretch_and_stops_at_max() {
        // egress at measured steps 10 and 50 (run steps 20, 60); after = 15:
        // perturbations after measured steps 26, 42 (no egress), then 66,
        // 82, 98 in a window of 100
        let poke = Poke::default();
        let calls = poke.calls.clone();
        let mut plan = RunPlan {
            warmup: 10,
            measure: 100,
            step_time: 1.0,
            clog_steps: None,
            stop_when_clogged: false,
            unclog_steps: Some(15),
            max_unclogs: None,
        };
        let mut e =
            engine(vec![20, 60], Vec::new()).with_unclog(Box::new(poke), Recycler::closed());
        let o = e.run(&plan, &mut |_| {}, None).unwrap();
        assert_eq!(
            (o.unclogs, o.steps, o.egress, o.stopped_early),
            (5, 100, 2, false)
        );
        assert_eq!(calls.lock().unwrap().len(), 5);
        assert_eq!(e.state.last_unclog, 98);
        // at most 2: the window ends after the second, at step 42
        plan.max_unclogs = Some(2);
        let poke = Poke::default();
        let mut e =
            engine(vec![20, 60], Vec::new()).with_unclog(Box::new(poke), Recycler::closed());
        let o = e.run(&plan, &mut |_| {}, None).unwrap();
        assert_eq!((o.unclogs, o.steps, o.stopped_early), (2, 42, true));
        assert_eq!(o.egress, 1);
    }

    #[test]
    fn clog_detection_on_a_synthetic_egress_sequence() {
        // measured steps 1..=100 are run steps 11..=110
        // egress at measured 5, 5, 40, 95: gaps 4 (start), 34, 54, 5 (end)
        let o = run(vec![3, 15, 15, 50, 105], 100, 54, false);
        assert_eq!(
            o.egress, 4,
            "warm-up egress is not counted; two in one step count twice"
        );
        assert_eq!(o.longest_gap, 54);
        assert!(!o.clogged, "a stretch of exactly clog_time is not clogged");
        assert!(run(vec![15, 50, 105], 100, 53, false).clogged);
        // a stretch touching the end of the window counts
        let tail = run(vec![15], 100, 60, false);
        assert_eq!(tail.longest_gap, 95);
        assert!(tail.clogged);
        // no egress at all: the whole window
        assert_eq!(run(vec![], 100, 1000, false).longest_gap, 100);
        // stopping early: as soon as the stretch exceeds the threshold
        let early = run(vec![15], 100, 20, true);
        assert!(early.clogged && early.stopped_early);
        assert_eq!(early.steps, 26);
        assert_eq!(early.longest_gap, 21);
    }
}
