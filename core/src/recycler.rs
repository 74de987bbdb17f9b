//! What happens to a particle that leaves: SPEC §2.4 and §3, for every model.

use std::collections::VecDeque;

use glam::DVec2;

use crate::error::{FieldError, Result};
use crate::event::{Event, Events};
use crate::exit::ExitRule;
use crate::particles::ParticleState;
use crate::reinjection::Reinjection;
use crate::rng::SimRng;
use crate::scene::Scene;
use crate::world::World;

/// Exits, reinjection and the queue of particles waiting outside, for any
/// dynamics, so that `N` is conserved the same way in every model.
///
/// A particle whose centre crosses the exit has left: the dynamics calls
/// [`Recycler::recycle`], which reports the egress and asks the
/// [`Reinjection`] rule where it comes back; if there is no room it waits
/// outside, first come first served, and [`Recycler::retry_waiting`] tries
/// again at the start of every later step. What a model keeps per particle
/// (its columns) is the model's to reset when a particle leaves.
///
/// The world's grid follows every move ([`World::move_to`],
/// [`World::activate`], [`World::deactivate`]).
#[derive(Debug, Clone)]
pub struct Recycler {
    exit: ExitRule,
    reinjection: Option<Box<dyn Reinjection>>,
    waiting: VecDeque<u32>,
}

impl Recycler {
    /// The recycler of a scene: `exit` compiled, `reinjection` set up for
    /// the scene (errors name the field under `reinjection`).
    pub fn new(
        exit: ExitRule,
        mut reinjection: Option<Box<dyn Reinjection>>,
        scene: &Scene,
    ) -> Result<Self, FieldError> {
        if let Some(r) = reinjection.as_mut() {
            r.setup(scene).map_err(|e| e.within("reinjection"))?;
        }
        Ok(Self {
            exit,
            reinjection,
            waiting: VecDeque::new(),
        })
    }

    /// Nothing ever leaves (a closed box).
    pub fn closed() -> Self {
        Self {
            exit: ExitRule::Never,
            reinjection: None,
            waiting: VecDeque::new(),
        }
    }

    /// Called once per replica before the first step: every particle that
    /// starts outside waits, in index order.
    pub fn setup(&mut self, world: &World) -> Result<()> {
        if !matches!(self.exit, ExitRule::Never) && self.reinjection.is_none() {
            return Err(FieldError::new(
                "reinjection",
                "particles can leave through the exit but no reinjection is configured",
            )
            .into());
        }
        let p = world.particles();
        self.waiting = (0..p.len() as u32)
            .filter(|&i| p.state[i as usize] == ParticleState::Waiting)
            .collect();
        Ok(())
    }

    /// The exit, compiled: a loop over many particles can look at which
    /// kind it is once, before it starts.
    pub fn exit(&self) -> &ExitRule {
        &self.exit
    }

    /// Whether a particle at `p` has left.
    #[inline(always)]
    pub fn has_left(&self, p: DVec2) -> bool {
        self.exit.has_left(p)
    }

    /// Whether particles can come back (there is a reinjection rule).
    #[inline(always)]
    pub fn reinjects(&self) -> bool {
        self.reinjection.is_some()
    }

    /// Whether some particle waits outside.
    #[inline(always)]
    pub fn has_waiting(&self) -> bool {
        !self.waiting.is_empty()
    }

    /// The particles waiting outside, first come first.
    pub fn waiting(&self) -> impl Iterator<Item = usize> + '_ {
        self.waiting.iter().map(|&i| i as usize)
    }

    /// Where particle `i` comes back, as the reinjection rule says (on
    /// sites: only onto a free site — exclusion — else it waits); refused,
    /// `Err(true)` when the refusal holds for every waiting particle
    /// ([`Reinjection::refusal_is_for_all`]).
    fn spot(&mut self, i: usize, world: &World, rng: &mut SimRng) -> Result<DVec2, bool> {
        let Some(reinjection) = self.reinjection.as_mut() else {
            return Err(false);
        };
        match reinjection.reinject(i, world, rng) {
            Some(p) if world.admits(i, p) => Ok(p),
            Some(_) => Err(false),
            None => Err(reinjection.refusal_is_for_all()),
        }
    }

    /// The start of a step: each waiting particle, first come first served,
    /// tries once to come back. `returned(i)` is told of each that did.
    pub fn retry_waiting(
        &mut self,
        world: &mut World,
        rng: &mut SimRng,
        events: &mut Events,
        mut returned: impl FnMut(usize),
    ) {
        for _ in 0..self.waiting.len() {
            let Some(i) = self.waiting.pop_front() else {
                break;
            };
            match self.spot(i as usize, world, rng) {
                Ok(pos) => {
                    world.activate(i as usize, pos);
                    events.push(Event::Reentry {
                        particle: i,
                        position: pos,
                    });
                    returned(i as usize);
                }
                // the rest would be refused too: they keep their order,
                // as after a round of refusals
                Err(true) => {
                    self.waiting.push_front(i);
                    break;
                }
                Err(false) => self.waiting.push_back(i),
            }
        }
    }

    /// Particle `i`, active and at its exit position, has left: reports the
    /// egress and brings it back, or queues it outside. Returns whether it
    /// came back (it is then active at its new position).
    pub fn recycle(
        &mut self,
        i: usize,
        world: &mut World,
        rng: &mut SimRng,
        events: &mut Events,
    ) -> bool {
        events.push(Event::Egress {
            particle: i as u32,
            position: world.position(i),
        });
        match self.spot(i, world, rng) {
            Ok(pos) => {
                world.move_to(i, pos);
                events.push(Event::Reentry {
                    particle: i as u32,
                    position: pos,
                });
                true
            }
            Err(_) => {
                world.deactivate(i);
                events.push(Event::Waiting { particle: i as u32 });
                self.waiting.push_back(i as u32);
                false
            }
        }
    }

    /// Particle `i`, active and at its exit position, has left, and goes
    /// to the back of the queue outside whatever the room inside: for a
    /// model whose particles come back at a rate of their own
    /// ([`Recycler::retry_first`]), as from a reservoir.
    pub fn retire(&mut self, i: usize, world: &mut World, events: &mut Events) {
        events.push(Event::Egress {
            particle: i as u32,
            position: world.position(i),
        });
        world.deactivate(i);
        events.push(Event::Waiting { particle: i as u32 });
        self.waiting.push_back(i as u32);
    }

    /// The particle first in the queue outside tries once to come back;
    /// which came back, if one did (one that finds no room stays first).
    pub fn retry_first(
        &mut self,
        world: &mut World,
        rng: &mut SimRng,
        events: &mut Events,
    ) -> Option<usize> {
        let &i = self.waiting.front()?;
        let pos = self.spot(i as usize, world, rng).ok()?;
        self.waiting.pop_front();
        world.activate(i as usize, pos);
        events.push(Event::Reentry {
            particle: i,
            position: pos,
        });
        Some(i as usize)
    }

    /// The queue, for a checkpoint.
    pub fn save_waiting(&self) -> Vec<u32> {
        self.waiting.iter().copied().collect()
    }

    /// Restores what [`Recycler::save_waiting`] saved, for a world of `n`
    /// particles.
    pub fn restore_waiting(&mut self, waiting: Vec<u32>, n: usize) -> Result<()> {
        if waiting.iter().any(|&i| i as usize >= n) {
            return Err(crate::checkpoint::mismatch(format!(
                "the saved waiting queue is not for {n} particles"
            )));
        }
        self.waiting = waiting.into();
        Ok(())
    }

    /// Heap memory of the queue.
    pub fn heap_bytes(&self) -> usize {
        self.waiting.capacity() * 4
    }
}
