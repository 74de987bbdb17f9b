//! The loop that runs one replica: warm-up, then measurement.
//!
//! ```text
//! setup dynamics
//! repeat warmup steps:   dynamics.step
//! setup observers
//! repeat measure steps:  dynamics.step → count egress, track clogging
//!                        → observers.on_event(each event), observers.observe(world)
//! finish observers → RunOutcome
//! ```

use std::sync::atomic::{AtomicBool, Ordering};

use serde::Serialize;

use crate::dynamics::Dynamics;
use crate::error::{Error, Result};
use crate::event::Events;
use crate::observer::Observer;
use crate::rng::SimRng;
use crate::world::World;

/// Which part of the run a step belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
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
    /// Whether the run stopped before the end of the window (clogged).
    pub stopped_early: bool,
    /// Each observer's result, keyed by its type name, in scenario order.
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
    fn tick(&mut self) -> Result<()> {
        self.pending += 1;
        if self.pending == PROGRESS_EVERY {
            self.flush(0);
            if self.stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                return Err(Error::Interrupted);
            }
        }
        Ok(())
    }

    /// Reports what is pending, plus `skipped` steps that will not run.
    fn flush(&mut self, skipped: u64) {
        (self.progress)(self.pending + skipped);
        self.pending = 0;
    }
}

/// Runs one replica.
pub struct Engine {
    /// The world being simulated.
    pub world: World,
    dynamics: Box<dyn Dynamics>,
    rng: SimRng,
    observers: Vec<Box<dyn Observer>>,
    events: Events,
    ready: bool,
}

impl Engine {
    /// An engine for a placed world.
    pub fn new(
        world: World,
        dynamics: Box<dyn Dynamics>,
        rng: SimRng,
        observers: Vec<Box<dyn Observer>>,
    ) -> Self {
        Self {
            world,
            dynamics,
            rng,
            observers,
            events: Events::default(),
            ready: false,
        }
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
        self.setup()?;
        let mut ticker = Ticker {
            pending: 0,
            progress,
            stop,
        };
        for _ in 0..plan.warmup {
            self.events.clear();
            self.dynamics
                .step(&mut self.world, &mut self.rng, &mut self.events)?;
            ticker.tick()?;
        }
        ticker.flush(0);

        for o in &mut self.observers {
            o.setup(&self.world, plan)?;
        }
        let mut egress = 0u64;
        let mut last_egress = 0u64;
        let mut longest_gap = 0u64;
        let mut steps = 0u64;
        let mut stopped_early = false;
        while steps < plan.measure {
            self.events.clear();
            self.dynamics
                .step(&mut self.world, &mut self.rng, &mut self.events)?;
            steps += 1;
            let info = StepInfo {
                phase: Phase::Measure,
                step: steps,
                time: steps as f64 * plan.step_time,
            };
            let left = self.events.egress_count();
            if left > 0 {
                egress += left;
                longest_gap = longest_gap.max(steps - last_egress - 1);
                last_egress = steps;
            } else if plan.stop_when_clogged
                && plan.clog_steps.is_some_and(|c| steps - last_egress > c)
            {
                stopped_early = true;
            }
            for o in &mut self.observers {
                for e in self.events.as_slice() {
                    o.on_event(e, &info);
                }
                o.observe(&self.world, &info);
            }
            ticker.tick()?;
            if stopped_early {
                break;
            }
        }
        // a replica stopped early reports the steps it will not run
        ticker.flush(plan.measure - steps);
        longest_gap = longest_gap.max(steps - last_egress);
        let clogged = plan.clog_steps.is_some_and(|c| longest_gap > c);
        let mut results = Vec::with_capacity(self.observers.len());
        for o in &mut self.observers {
            let value = o.finish(&self.world, plan)?;
            results.push((o.typetag_name().to_string(), value));
        }
        Ok(RunOutcome {
            egress,
            steps,
            time: steps as f64 * plan.step_time,
            longest_gap,
            clogged,
            stopped_early,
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

    fn run(egress_at: Vec<u64>, measure: u64, clog: u64, stop: bool) -> RunOutcome {
        let scene = Scene::new(vec![Box::new(Floor)], 1.0, 1.0, 1.0).unwrap();
        let world = World::new(
            Arc::new(scene),
            Particles::new(vec![1.0], vec![1.0], vec![0]),
        );
        let dynamics = Box::new(Scripted { step: 0, egress_at });
        let mut engine = Engine::new(world, dynamics, crate::rng::stream(1, 1), Vec::new());
        let plan = RunPlan {
            warmup: 10,
            measure,
            step_time: 1.0,
            clog_steps: Some(clog),
            stop_when_clogged: stop,
        };
        engine.run(&plan, &mut |_| {}, None).unwrap()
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
        assert!(
            !o.clogged,
            "a stretch of exactly clog_cycles is not clogged"
        );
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
