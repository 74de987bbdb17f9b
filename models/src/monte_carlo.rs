//! The Monte Carlo position-update cycle (SPEC §2).

use std::collections::VecDeque;

use discflow_core::exit::ExitRule;
use discflow_core::serde_json;
use discflow_core::{
    AcceptanceRule, Dynamics, Event, Events, FieldError, Model, MoveProposal, ParticleState,
    PluginInfo, PluginKind, Reinjection, Result, SimRng, World, inventory, rng,
};
use serde::{Deserialize, Serialize};

use crate::{GaussianTetris, HardCore, UniformDisc};

/// The Monte Carlo model: every cycle, each particle in a fresh random order
/// gets one trial move from `proposal`, kept if `acceptance` agrees.
///
/// ```toml
/// [model]
/// type = "MonteCarlo"
/// proposal = { type = "GaussianTetris", sigma = 0.05, alpha = 0.333 }
/// acceptance = { type = "HardCore" }   # optional: HardCore is the default
/// ```
///
/// `run.warmup` and `run.measure` count position-update cycles.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// The trial move.
    pub proposal: Box<dyn MoveProposal>,
    /// The acceptance rule.
    #[serde(default = "hard_core")]
    pub acceptance: Box<dyn AcceptanceRule>,
}

fn hard_core() -> Box<dyn AcceptanceRule> {
    Box::new(HardCore {})
}

#[typetag::serde]
impl Model for MonteCarlo {
    fn validate(&self) -> Result<(), FieldError> {
        self.proposal.validate().map_err(|e| e.within("proposal"))?;
        self.acceptance
            .validate()
            .map_err(|e| e.within("acceptance"))
    }

    fn steps(&self, duration: f64) -> Result<u64, String> {
        if duration.is_finite() && duration >= 0.0 && duration.fract() == 0.0 {
            Ok(duration as u64)
        } else {
            Err(format!(
                "the Monte Carlo model counts position-update cycles: expected a whole number >= 0, got {duration}"
            ))
        }
    }

    fn step_time(&self) -> f64 {
        1.0
    }

    fn hard_core(&self) -> bool {
        self.acceptance.hard_core()
    }

    fn time_unit(&self) -> &'static str {
        "cycle"
    }

    fn build(
        &self,
        _world: &World,
        exit: ExitRule,
        reinjection: Option<Box<dyn Reinjection>>,
    ) -> Result<Box<dyn Dynamics>> {
        // Built-in plugins run monomorphised (inlined); anything else through
        // the same loop with a virtual call per trial.
        let proposal = (*self.proposal).as_any().downcast_ref::<GaussianTetris>();
        let acceptance = (*self.acceptance).as_any().downcast_ref::<HardCore>();
        let disc = (*self.proposal).as_any().downcast_ref::<UniformDisc>();
        if let (Some(p), Some(a)) = (disc, acceptance) {
            let dynamics = MonteCarloDynamics::new(Box::new(*p), Box::new(*a), exit, reinjection);
            return Ok(Box::new(dynamics));
        }
        Ok(match (proposal, acceptance) {
            (Some(p), Some(a)) => Box::new(MonteCarloDynamics::new(
                Box::new(*p),
                Box::new(*a),
                exit,
                reinjection,
            )),
            (None, Some(a)) => Box::new(MonteCarloDynamics::<dyn MoveProposal, HardCore>::new(
                self.proposal.clone(),
                Box::new(*a),
                exit,
                reinjection,
            )),
            _ => Box::new(
                MonteCarloDynamics::<dyn MoveProposal, dyn AcceptanceRule>::new(
                    self.proposal.clone(),
                    self.acceptance.clone(),
                    exit,
                    reinjection,
                ),
            ),
        })
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Model,
        name: "MonteCarlo",
        summary: "Tetris-like position-update cycles: one trial move per particle per cycle, random order (SPEC §2)",
        example: "type = \"MonteCarlo\"\nproposal = { type = \"GaussianTetris\", sigma = 0.05, alpha = 0.333 }\nacceptance = { type = \"HardCore\" }   # optional, default HardCore",
    }
}

/// One replica's Monte Carlo state, generic over the proposal and the
/// acceptance rule so that built-in combinations are inlined.
pub struct MonteCarloDynamics<P: ?Sized + MoveProposal, A: ?Sized + AcceptanceRule> {
    proposal: Box<P>,
    acceptance: Box<A>,
    exit: ExitRule,
    reinjection: Option<Box<dyn Reinjection>>,
    order: Vec<u32>,
    /// A particle is skipped while `skip[i] >= cycle`: set to the cycle in
    /// which it re-entered, and to `u64::MAX` while it waits outside.
    skip: Vec<u64>,
    waiting: VecDeque<u32>,
    cycle: u64,
}

impl<P: ?Sized + MoveProposal, A: ?Sized + AcceptanceRule> MonteCarloDynamics<P, A> {
    /// The dynamics for one replica.
    pub fn new(
        proposal: Box<P>,
        acceptance: Box<A>,
        exit: ExitRule,
        reinjection: Option<Box<dyn Reinjection>>,
    ) -> Self {
        Self {
            proposal,
            acceptance,
            exit,
            reinjection,
            order: Vec::new(),
            skip: Vec::new(),
            waiting: VecDeque::new(),
            cycle: 0,
        }
    }

    /// Particles waiting outside for room to re-enter, first come first.
    pub fn waiting(&self) -> impl Iterator<Item = usize> + '_ {
        self.waiting.iter().map(|i| *i as usize)
    }

    /// Brings particle `i` back in (`in_grid`: it is still in the grid at its
    /// exit position) or queues it outside.
    fn reinject(
        &mut self,
        i: usize,
        in_grid: bool,
        world: &mut World,
        rng: &mut SimRng,
        events: &mut Events,
    ) -> bool {
        let spot = match self.reinjection.as_mut() {
            Some(r) => r.reinject(i, world, rng),
            None => None,
        };
        let p = world.particles_mut();
        p.streak[i] = 0;
        match spot {
            Some(pos) => {
                if in_grid {
                    world.move_to(i, pos);
                } else {
                    world.activate(i, pos);
                }
                self.skip[i] = self.cycle;
                events.push(Event::Reentry {
                    particle: i as u32,
                    position: pos,
                });
                true
            }
            None => {
                if in_grid {
                    world.deactivate(i);
                    events.push(Event::Waiting { particle: i as u32 });
                }
                self.skip[i] = u64::MAX;
                false
            }
        }
    }
}

impl<P: ?Sized + MoveProposal, A: ?Sized + AcceptanceRule> Dynamics for MonteCarloDynamics<P, A> {
    fn setup(&mut self, world: &mut World, _rng: &mut SimRng) -> Result<()> {
        let n = world.len();
        if n > u32::MAX as usize {
            return Err(FieldError::new("particles", "more than 2^32 particles").into());
        }
        self.order = (0..n as u32).collect();
        self.skip = vec![0; n];
        self.waiting.clear();
        for i in 0..n {
            if world.particles().state[i] == ParticleState::Waiting {
                self.skip[i] = u64::MAX;
                self.waiting.push_back(i as u32);
            }
        }
        if !matches!(self.exit, ExitRule::Never) && self.reinjection.is_none() {
            return Err(FieldError::new(
                "reinjection",
                "particles can leave through the exit but no reinjection is configured",
            )
            .into());
        }
        self.proposal.setup(world)?;
        self.acceptance.setup(world)
    }

    fn heap_bytes(&self) -> usize {
        self.order.capacity() * 4 + self.skip.capacity() * 8 + self.waiting.capacity() * 4
    }

    fn save_state(&self) -> Result<serde_json::Value> {
        let state = McState {
            order: self.order.clone(),
            skip: self.skip.clone(),
            waiting: self.waiting.iter().copied().collect(),
            cycle: self.cycle,
        };
        discflow_core::checkpoint::save_state(&state)
    }

    fn restore_state(&mut self, world: &World, state: serde_json::Value) -> Result<()> {
        let s: McState = discflow_core::checkpoint::load_state("Monte Carlo", state)?;
        let n = world.len();
        let ok = s.order.len() == n
            && s.skip.len() == n
            && s.order.iter().all(|&i| (i as usize) < n)
            && s.waiting.iter().all(|&i| (i as usize) < n);
        if !ok {
            return Err(discflow_core::checkpoint::mismatch(format!(
                "the saved Monte Carlo state is not for {n} particles"
            )));
        }
        self.order = s.order;
        self.skip = s.skip;
        self.waiting = s.waiting.into();
        self.cycle = s.cycle;
        Ok(())
    }

    fn step(&mut self, world: &mut World, rng: &mut SimRng, events: &mut Events) -> Result<()> {
        self.cycle += 1;
        // Particles waiting outside try first, first come first served.
        for _ in 0..self.waiting.len() {
            let Some(i) = self.waiting.pop_front() else {
                break;
            };
            if !self.reinject(i as usize, false, world, rng, events) {
                self.waiting.push_back(i);
            }
        }

        rng::shuffle(rng, &mut self.order);
        let cycle = self.cycle;
        // A particle is skipped only while it waits outside or in the cycle
        // it came back in; with nobody waiting and no reinjection (a closed
        // or periodic box) there is nothing to look up.
        let may_skip = self.reinjection.is_some() || !self.waiting.is_empty();
        for k in 0..self.order.len() {
            let i = self.order[k] as usize;
            if may_skip && self.skip[i] >= cycle {
                continue;
            }
            let from = world.position(i);
            let to = from + self.proposal.propose(i, world, rng);
            let cell = world.grid().raw_coords(to);
            if self.acceptance.accept_at(i, from, to, cell, world, rng) {
                world.move_to_at(i, to, cell);
                world.particles_mut().record_accepted(i);
                if self.exit.has_left(to) {
                    events.push(Event::Egress {
                        particle: i as u32,
                        position: to,
                    });
                    if !self.reinject(i, true, world, rng, events) {
                        self.waiting.push_back(i as u32);
                    }
                }
            } else {
                world.particles_mut().record_rejected(i);
            }
        }
        Ok(())
    }
}

/// What a checkpoint keeps of [`MonteCarloDynamics`]: the permutation is
/// shuffled in place every cycle, so its current order is part of the state.
#[derive(Serialize, Deserialize)]
struct McState {
    order: Vec<u32>,
    skip: Vec<u64>,
    waiting: Vec<u32>,
    cycle: u64,
}
