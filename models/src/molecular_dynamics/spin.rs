//! What the integrator does besides moving the discs' centres: nothing
//! ([`NoSpin`], frictionless discs), or turn them under the torques of a
//! friction law ([`crate::molecular_dynamics::rotation::Rotation`]).
//!
//! The integrator is generic over it, so the frictionless force loop is
//! the same code as without the option (the same bits, the same speed).

use discflow_core::serde_json::Value;
use discflow_core::{ContactLaw, DVec2, Result, World};

use super::forces::{Fixed, ForceScratch, accelerations};
use crate::neighbor_list::NeighborList;

/// One replica's rotational state and its force pass.
pub trait Spin: Send {
    /// Sizes its arrays for `world` (before the first force pass).
    fn setup(&mut self, world: &World);

    /// Fills `acc` with every particle's acceleration (and its own angular
    /// accelerations) from the current state; `dt` is the time since the
    /// last force pass (0 at the first), by which contact histories
    /// advance.
    #[allow(clippy::too_many_arguments)]
    fn accelerations<C: ?Sized + ContactLaw>(
        &mut self,
        contact: &C,
        neighbors: &NeighborList,
        world: &World,
        fixed: &Fixed,
        acc: &mut [DVec2],
        scratch: &mut ForceScratch,
        parallel: bool,
        dt: f64,
    );

    /// The first half kick of the angular velocities and the drift of the
    /// angles.
    fn kick_and_turn(&mut self, world: &mut World, dt: f64);

    /// The second half kick of the angular velocities.
    fn kick(&mut self, world: &mut World, dt: f64);

    /// Particle `i` left the system: it forgets its spin and its contacts.
    fn left(&mut self, world: &mut World, i: usize);

    /// What a checkpoint keeps (`None`: nothing).
    fn save(&self) -> Result<Option<Value>>;

    /// Puts back what [`Spin::save`] kept, for `n` particles.
    fn restore(&mut self, saved: Option<Value>, n: usize) -> Result<()>;

    /// Heap memory.
    fn heap_bytes(&self) -> usize;
}

/// Discs that do not turn: the frictionless model.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoSpin;

impl Spin for NoSpin {
    fn setup(&mut self, _world: &World) {}

    #[inline(always)]
    fn accelerations<C: ?Sized + ContactLaw>(
        &mut self,
        contact: &C,
        neighbors: &NeighborList,
        world: &World,
        fixed: &Fixed,
        acc: &mut [DVec2],
        scratch: &mut ForceScratch,
        parallel: bool,
        _dt: f64,
    ) {
        accelerations(contact, neighbors, world, fixed, acc, scratch, parallel);
    }

    #[inline(always)]
    fn kick_and_turn(&mut self, _world: &mut World, _dt: f64) {}

    #[inline(always)]
    fn kick(&mut self, _world: &mut World, _dt: f64) {}

    fn left(&mut self, _world: &mut World, _i: usize) {}

    fn save(&self) -> Result<Option<Value>> {
        Ok(None)
    }

    fn restore(&mut self, saved: Option<Value>, _n: usize) -> Result<()> {
        match saved {
            None => Ok(()),
            Some(_) => Err(discflow_core::checkpoint::mismatch(
                "the checkpoint holds rotating discs, the scenario's do not rotate (no friction)"
                    .to_string(),
            )),
        }
    }

    fn heap_bytes(&self) -> usize {
        0
    }
}
