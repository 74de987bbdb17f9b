//! Things that happen during a step, reported by the dynamics to the engine
//! and the observers.

use glam::DVec2;

/// One event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Event {
    /// A particle crossed the exit; `position` is where it was accepted.
    Egress {
        /// Particle id.
        particle: u32,
        /// Position below the exit line.
        position: DVec2,
    },
    /// A particle re-entered the system at `position`.
    Reentry {
        /// Particle id.
        particle: u32,
        /// Where it came back.
        position: DVec2,
    },
    /// A particle that left found no room and waits outside.
    Waiting {
        /// Particle id.
        particle: u32,
    },
}

/// The events of the current step (reused: no allocation in steady state).
#[derive(Debug, Default, Clone)]
pub struct Events {
    list: Vec<Event>,
}

impl Events {
    /// Records an event.
    #[inline]
    pub fn push(&mut self, e: Event) {
        self.list.push(e);
    }

    /// This step's events, in order.
    pub fn as_slice(&self) -> &[Event] {
        &self.list
    }

    /// Forgets this step's events.
    pub fn clear(&mut self) {
        self.list.clear();
    }

    /// Number of egress events this step.
    pub fn egress_count(&self) -> u64 {
        self.list
            .iter()
            .filter(|e| matches!(e, Event::Egress { .. }))
            .count() as u64
    }
}
