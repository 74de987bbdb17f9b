//! The loop that runs one replica: warm-up, then measurement.
//!
//! ```text
//! setup dynamics
//! warm-up:  repeat until plan.warmup:  dt = dynamics.step; the clock advances
//! setup observers and monitors
//! measure:  repeat until plan.measure: dt = dynamics.step; the clock advances
//!                                      → each observer: on_event(each event);
//!                                        observe(world) when its trigger fires
//!                                      → each monitor: after_step (egress count,
//!                                        clog watch, unclogging); one may end
//!                                        the window
//! finish observers and monitors → RunOutcome
//! ```
//!
//! The engine knows no physics and no flow: what counts as egress, a clog or
//! its cure are monitors ([`crate::monitor`]); it orders the calls and keeps
//! the model's clock ([`crate::clock`]).

use std::sync::atomic::{AtomicBool, Ordering};

use serde::{Deserialize, Serialize};

use crate::checkpoint::{Checkpoint, ParticleSnapshot, RunState};
use crate::clock::{Clock, Mark, Span};
use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::event::Events;
use crate::invariants::{self, Expectations};
use crate::monitor::Monitor;
use crate::observer::{self, Observer, Scheduled};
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

/// Where the run is, as seen by observers and monitors.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepInfo {
    /// Which window.
    pub phase: Phase,
    /// Steps done in this window, this one included (1-based).
    pub step: u64,
    /// Model time since the window started, after this step.
    pub time: f64,
    /// Model time since the window started, before this step.
    pub start: f64,
}

impl StepInfo {
    /// Steps and model time since the window started, after this step.
    pub fn mark(&self) -> Mark {
        Mark {
            step: self.step,
            time: self.time,
        }
    }
}

/// How long to run: the model's clock and the two windows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPlan {
    /// How the model's time advances.
    pub clock: Clock,
    /// The warm-up.
    pub warmup: Span,
    /// The measurement window.
    pub measure: Span,
}

impl RunPlan {
    /// A plan of whole steps of `step_time` each (a fixed clock).
    pub fn steps(warmup: u64, measure: u64, step_time: f64) -> Self {
        Self {
            clock: Clock::Fixed(step_time),
            warmup: Span::Steps(warmup),
            measure: Span::Steps(measure),
        }
    }

    /// Steps in the warm-up: exact for a fixed clock, about for a variable
    /// one.
    pub fn warmup_steps(&self) -> u64 {
        self.clock.steps_in(self.warmup)
    }

    /// Steps in the measurement window (exact, or about: as
    /// [`RunPlan::warmup_steps`]).
    pub fn measure_steps(&self) -> u64 {
        self.clock.steps_in(self.measure)
    }

    /// Steps in both windows, for progress.
    pub fn total_steps(&self) -> u64 {
        self.warmup_steps() + self.measure_steps()
    }

    /// Model time of the measurement window: `steps × step` for a fixed
    /// clock.
    pub fn measure_time(&self) -> f64 {
        match self.measure {
            Span::Steps(n) => self.clock.time_of(n, 0.0),
            Span::Time(t) => t,
        }
    }

    /// The time of one step, if every step has the same.
    pub fn step_time(&self) -> Option<f64> {
        self.clock.step()
    }
}

/// What a finished run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// Steps measured (less than planned when stopped early).
    pub steps: u64,
    /// Model time measured.
    pub time: f64,
    /// Whether a monitor ended the window early (a clogged run, the last
    /// perturbation allowed).
    pub stopped_early: bool,
    /// Each monitor's result, in the order given, under its name.
    pub monitors: Vec<(String, serde_json::Value)>,
    /// Each observer's result, in scenario order, keyed as
    /// [`observer::keys`] says (its type name, `Name_2` for a second one).
    pub observers: Vec<(String, serde_json::Value)>,
}

impl RunOutcome {
    /// The result of the monitor called `name`.
    pub fn monitor(&self, name: &str) -> Option<&serde_json::Value> {
        self.monitors
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v)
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
    /// Hand a checkpoint to `on_checkpoint` every this much, counted from
    /// the start of the warm-up (steps for a fixed clock, model time for a
    /// variable one).
    pub checkpoint_every: Option<Span>,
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
    monitors: Vec<Box<dyn Monitor>>,
    events: Events,
    ready: bool,
    state: RunState,
    count: usize,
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
            monitors: Vec::new(),
            events: Events::default(),
            ready: false,
            state: RunState::default(),
            count,
        }
    }

    /// The engine with monitors of the flow, run in this order after each
    /// measured step ([`crate::monitor`]).
    pub fn with_monitors(mut self, monitors: Vec<Box<dyn Monitor>>) -> Self {
        self.monitors = monitors;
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

    /// Advances `n` steps without measuring (for tools and benchmarks);
    /// the model time they advanced.
    pub fn advance(&mut self, n: u64) -> Result<f64> {
        self.setup()?;
        let mut time = 0.0;
        for _ in 0..n {
            self.events.clear();
            time += self
                .dynamics
                .step(&mut self.world, &mut self.rng, &mut self.events)?;
        }
        Ok(time)
    }

    /// Advances one step and returns its events (for tools and tests).
    pub fn step_once(&mut self) -> Result<&[crate::event::Event]> {
        Ok(self.step_timed()?.1)
    }

    /// Advances one step: the model time it advanced, and its events.
    pub fn step_timed(&mut self) -> Result<(f64, &[crate::event::Event])> {
        self.setup()?;
        self.events.clear();
        let dt = self
            .dynamics
            .step(&mut self.world, &mut self.rng, &mut self.events)?;
        Ok((dt, self.events.as_slice()))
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
        let measuring = self.state.phase == Phase::Measure;
        let observers = if measuring {
            self.observers
                .iter()
                .map(|o| o.observer.save_state())
                .collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        let monitors = if measuring {
            self.monitors
                .iter()
                .map(|m| m.save_state())
                .collect::<Result<Vec<_>>>()?
        } else {
            Vec::new()
        };
        Ok(Checkpoint {
            run: self.state,
            rng: self.rng.clone(),
            particles: ParticleSnapshot::of(self.world.particles()),
            dynamics: self.dynamics.save_state()?,
            monitors,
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
        if [s.position.len(), s.velocity.len(), s.state.len()]
            .iter()
            .any(|&k| k != n)
        {
            return Err(bad(format!(
                "it holds {} particles, the scenario has {n}",
                s.position.len()
            )));
        }
        let window = match cp.run.phase {
            Phase::Warmup => plan.warmup,
            Phase::Measure => plan.measure,
        };
        if let Span::Steps(limit) = window
            && cp.run.done > limit
        {
            return Err(bad(format!(
                "it is {} steps into a window of {limit}",
                cp.run.done
            )));
        }
        let measuring = cp.run.phase == Phase::Measure;
        let (observers, monitors) = if measuring {
            (self.observers.len(), self.monitors.len())
        } else {
            (0, 0)
        };
        if cp.observers.len() != observers {
            return Err(bad(format!(
                "it holds {} observers' states, the scenario has {observers}",
                cp.observers.len()
            )));
        }
        if cp.monitors.len() != monitors {
            return Err(bad(format!(
                "it holds {} monitors' states, the scenario has {monitors}",
                cp.monitors.len()
            )));
        }
        {
            let p = self.world.particles_mut();
            p.position.clone_from(&s.position);
            p.velocity.clone_from(&s.velocity);
            p.state.clone_from(&s.state);
            p.columns.restore(&s.columns, &s.reals, n).map_err(bad)?;
        }
        self.world.rebuild_grid();
        self.ready = false;
        self.setup()?;
        self.dynamics.restore_state(&self.world, cp.dynamics)?;
        if measuring {
            for (o, state) in self.observers.iter_mut().zip(cp.observers) {
                o.observer.setup(&self.world, plan)?;
                o.observer.restore_state(state)?;
            }
            for (m, state) in self.monitors.iter_mut().zip(cp.monitors) {
                m.setup(plan);
                m.restore_state(state)?;
            }
        }
        self.rng = cp.rng;
        self.state = cp.run;
        Ok(())
    }

    /// The window's time now: steps × step for a fixed clock, the sum of
    /// the steps' times for a variable one.
    fn now(&self, plan: &RunPlan) -> f64 {
        plan.clock.time_of(self.state.done, self.state.summed)
    }

    /// One step of the dynamics, and the clock moved on by the time it
    /// reports.
    fn step(&mut self, plan: &RunPlan) -> Result<StepInfo> {
        let start = self.now(plan);
        self.events.clear();
        let dt = self
            .dynamics
            .step(&mut self.world, &mut self.rng, &mut self.events)?;
        let st = &mut self.state;
        st.done += 1;
        if matches!(plan.clock, Clock::Variable { .. }) && !(dt.is_finite() && dt >= 0.0) {
            return Err(Error::Run {
                step: st.done,
                message: format!(
                    "the model reported a step of {dt} model time (expected a finite time >= 0)"
                ),
            });
        }
        st.summed += dt;
        Ok(StepInfo {
            phase: st.phase,
            step: st.done,
            time: plan.clock.time_of(st.done, st.summed),
            start,
        })
    }

    /// After a step (`info`, in `phase`): invariant checks, checkpoints, a
    /// stop request.
    fn after_step(
        &mut self,
        plan: &RunPlan,
        info: &StepInfo,
        ticker: &mut Ticker<'_>,
        ctl: &mut RunControl<'_>,
    ) -> Result<()> {
        // counted from the start of the warm-up
        let (before_steps, before_time) = match info.phase {
            Phase::Warmup => (0, 0.0),
            Phase::Measure => (self.state.warmup_steps, self.state.warmup_time),
        };
        let global = before_steps + info.step;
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
        let due = ctl.checkpoint_every.is_some_and(|every| match every {
            Span::Steps(k) => global.is_multiple_of(k) && global < plan.total_steps(),
            Span::Time(_) => every.due(global, before_time + info.start, before_time + info.time),
        });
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
        ctl.checkpoint_every = ctl.checkpoint_every.filter(|k| match k {
            Span::Steps(k) => *k > 0,
            Span::Time(t) => *t > 0.0,
        });
        ctl.check_every = ctl.check_every.filter(|k| *k > 0);
        if self.state.phase == Phase::Warmup {
            self.warm_up(plan, &mut ticker, &mut ctl)?;
        }
        let stopped_early = self.measure(plan, &mut ticker, &mut ctl)?;
        self.outcome(plan, stopped_early)
    }

    /// The rest of the warm-up, then the observers' and monitors' setup.
    fn warm_up(
        &mut self,
        plan: &RunPlan,
        ticker: &mut Ticker<'_>,
        ctl: &mut RunControl<'_>,
    ) -> Result<()> {
        while !plan.warmup.reached(self.state.done, self.now(plan)) {
            let info = self.step(plan)?;
            self.after_step(plan, &info, ticker, ctl)?;
        }
        ticker.flush(plan.warmup_steps().saturating_sub(self.state.done));
        for o in &mut self.observers {
            o.observer.setup(&self.world, plan)?;
        }
        for m in &mut self.monitors {
            m.setup(plan);
        }
        self.state = RunState {
            phase: Phase::Measure,
            warmup_steps: self.state.done,
            warmup_time: self.now(plan),
            ..RunState::default()
        };
        Ok(())
    }

    /// The rest of the measurement window; whether a monitor ended it early.
    fn measure(
        &mut self,
        plan: &RunPlan,
        ticker: &mut Ticker<'_>,
        ctl: &mut RunControl<'_>,
    ) -> Result<bool> {
        while !plan.measure.reached(self.state.done, self.now(plan)) {
            let info = self.step(plan)?;
            let steps = info.step;
            for o in &mut self.observers {
                for e in self.events.as_slice() {
                    o.observer.on_event(e, &info);
                }
                if o.trigger.fires(&info) {
                    o.observer.observe(&self.world, &info);
                }
            }
            let (mut stopped_early, mut perturbed) = (false, false);
            for m in &mut self.monitors {
                let verdict = m.after_step(
                    self.events.as_slice(),
                    &info,
                    &mut self.world,
                    &mut self.rng,
                )?;
                stopped_early |= verdict.end_window;
                perturbed |= verdict.perturbed;
            }
            if perturbed {
                self.dynamics.world_changed(&self.world)?;
            }
            if stopped_early {
                ticker.tick();
                ticker.flush(plan.measure_steps().saturating_sub(steps));
                return Ok(true);
            }
            self.after_step(plan, &info, ticker, ctl)?;
        }
        ticker.flush(plan.measure_steps().saturating_sub(self.state.done));
        Ok(false)
    }

    /// The observers' and monitors' results of a finished window.
    fn outcome(&mut self, plan: &RunPlan, stopped_early: bool) -> Result<RunOutcome> {
        let end = Mark {
            step: self.state.done,
            time: self.now(plan),
        };
        let keys = observer::keys(self.observers.iter().map(|o| o.observer.typetag_name()));
        let mut results = Vec::with_capacity(self.observers.len());
        for (o, key) in self.observers.iter_mut().zip(keys) {
            let value = o.observer.finish(&self.world, plan)?;
            results.push((key, value));
        }
        let monitors = self
            .monitors
            .iter()
            .map(|m| (m.name().to_string(), m.finish(end)))
            .collect();
        Ok(RunOutcome {
            steps: end.step,
            time: end.time,
            stopped_early,
            monitors,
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
    use crate::monitor::Verdict;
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
    /// of the run, warm-up included), and step times from a list, in turn.
    struct Scripted {
        step: u64,
        egress_at: Vec<u64>,
        times: Vec<f64>,
    }

    impl Dynamics for Scripted {
        fn step(&mut self, _w: &mut World, _r: &mut SimRng, events: &mut Events) -> Result<f64> {
            self.step += 1;
            for _ in self.egress_at.iter().filter(|s| **s == self.step) {
                events.push(Event::Egress {
                    particle: 0,
                    position: DVec2::ZERO,
                });
            }
            Ok(self.times[(self.step as usize - 1) % self.times.len()])
        }
    }

    /// Counts the calls it gets.
    #[derive(Debug, Clone, Default, Serialize, Deserialize)]
    struct Counter {
        #[serde(skip)]
        observed: Vec<(u64, f64)>,
        #[serde(skip)]
        events: u64,
    }

    #[typetag::serde]
    impl Observer for Counter {
        fn on_event(&mut self, _event: &Event, _info: &StepInfo) {
            self.events += 1;
        }
        fn observe(&mut self, _world: &World, info: &StepInfo) {
            self.observed.push((info.step, info.time));
        }
        fn finish(&mut self, _world: &World, _plan: &RunPlan) -> Result<serde_json::Value> {
            let steps: Vec<u64> = self.observed.iter().map(|o| o.0).collect();
            let times: Vec<f64> = self.observed.iter().map(|o| o.1).collect();
            Ok(serde_json::json!({ "observed": steps, "times": times, "events": self.events }))
        }
    }

    /// Ends the window after the step with the `n`th egress.
    #[derive(Debug, Clone)]
    struct AfterEgress {
        n: u64,
        seen: u64,
    }

    impl Monitor for AfterEgress {
        fn name(&self) -> &'static str {
            "after"
        }
        fn after_step(
            &mut self,
            events: &[Event],
            _info: &StepInfo,
            _w: &mut World,
            _r: &mut SimRng,
        ) -> Result<Verdict> {
            self.seen += events.len() as u64;
            Ok(if self.seen >= self.n {
                Verdict::END_WINDOW
            } else {
                Verdict::CONTINUE
            })
        }
        fn finish(&self, end: Mark) -> serde_json::Value {
            serde_json::json!({ "seen": self.seen, "end": end.step })
        }
        fn save_state(&self) -> Result<serde_json::Value> {
            Ok(self.seen.into())
        }
        fn restore_state(&mut self, state: serde_json::Value) -> Result<()> {
            self.seen = crate::checkpoint::load_state("after", state)?;
            Ok(())
        }
    }

    fn engine(egress_at: Vec<u64>, times: Vec<f64>, observers: Vec<Scheduled>) -> Engine {
        let scene = Scene::new(vec![Box::new(Floor)], 1.0, 1.0, 1.0).unwrap();
        let world = World::new(
            Arc::new(scene),
            Particles::new(vec![1.0], vec![1.0], vec![0]),
        );
        let dynamics = Box::new(Scripted {
            step: 0,
            egress_at,
            times,
        });
        Engine::new(world, dynamics, crate::rng::stream(1, 1), observers)
    }

    fn scheduled(trigger: Trigger) -> Scheduled {
        Scheduled {
            observer: Box::new(Counter::default()),
            trigger,
        }
    }

    #[test]
    fn triggers_schedule_observe_and_every_observer_sees_every_event() {
        let observers = vec![
            scheduled(Trigger::EVERY_STEP),
            scheduled(Trigger::every(7)),
            scheduled(Trigger::NEVER),
        ];
        // egress at run steps 12 and 30: measured steps 2 and 20
        let mut e = engine(vec![12, 30], vec![1.0], observers);
        let plan = RunPlan::steps(10, 30, 1.0);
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
        assert_eq!((o.steps, o.time, o.stopped_early), (30, 30.0, false));
    }

    #[test]
    fn a_fixed_clock_counts_time_as_steps_times_the_step_whatever_the_steps_report() {
        // the dynamics report 0.25, but the model says every step is 0.1
        let mut e = engine(vec![], vec![0.25], vec![scheduled(Trigger::every(4))]);
        let plan = RunPlan::steps(3, 8, 0.1);
        let o = e.run(&plan, &mut |_| {}, None).unwrap();
        assert_eq!(o.time, 8.0 * 0.1);
        assert_eq!(
            o.observers[0].1["times"],
            serde_json::json!([4.0 * 0.1, 8.0 * 0.1])
        );
    }

    #[test]
    fn a_variable_clock_sums_the_steps_and_its_windows_and_triggers_are_model_time() {
        // steps of 0.5, 1.5, 1.0 in turn: warm-up of 2.0 takes 2 steps (0.5 + 1.5)
        let times = vec![0.5, 1.5, 1.0];
        let observers = vec![
            scheduled(Trigger::every_time(2.0)),
            scheduled(Trigger::NEVER),
        ];
        let mut e = engine(vec![], times, observers);
        let plan = RunPlan {
            clock: Clock::Variable { typical: 1.0 },
            warmup: Span::Time(2.0),
            measure: Span::Time(5.0),
        };
        let mut reported = 0;
        let o = e.run(&plan, &mut |n| reported += n, None).unwrap();
        // measured steps: 1.0, 0.5, 1.5, 1.0, 0.5, 1.5 → ends 1, 1.5, 3, 4, 4.5, 6
        assert_eq!((o.steps, o.time), (6, 6.0));
        // due after the steps that reach or cross 2 and 4 (and 6)
        assert_eq!(o.observers[0].1["observed"], serde_json::json!([3, 4, 6]));
        assert_eq!(
            o.observers[0].1["times"],
            serde_json::json!([3.0, 4.0, 6.0])
        );
        // progress told in steps: 2 of the warm-up, 6 measured; each window
        // tops up to the steps it was expected to take (2, 5)
        assert_eq!(reported, 8);
    }

    #[test]
    fn a_variable_step_that_reports_no_time_is_an_error() {
        let mut e = engine(vec![], vec![1.0, f64::NAN], vec![]);
        let plan = RunPlan {
            clock: Clock::Variable { typical: 1.0 },
            warmup: Span::Time(0.0),
            measure: Span::Time(5.0),
        };
        let err = e.run(&plan, &mut |_| {}, None).unwrap_err().to_string();
        assert!(
            err.contains("step 2") && err.contains("reported a step of NaN model time"),
            "{err}"
        );
    }

    #[test]
    fn monitors_run_after_the_observers_and_may_end_the_window() {
        // egress at measured steps 3 and 5; the monitor ends it after the 2nd
        let mut e = engine(
            vec![13, 15],
            vec![1.0],
            vec![scheduled(Trigger::EVERY_STEP)],
        )
        .with_monitors(vec![Box::new(AfterEgress { n: 2, seen: 0 })]);
        let plan = RunPlan::steps(10, 100, 1.0);
        let mut reported = 0;
        let o = e.run(&plan, &mut |n| reported += n, None).unwrap();
        assert_eq!((o.steps, o.stopped_early), (5, true));
        assert_eq!(
            o.monitor("after"),
            Some(&serde_json::json!({"seen": 2, "end": 5}))
        );
        // the observers saw the last step too
        assert_eq!(o.observers[0].1["observed"].as_array().unwrap().len(), 5);
        assert_eq!(reported, 110, "the steps left out are reported done");
    }
}
