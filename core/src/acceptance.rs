//! Acceptance of trial moves.

use std::fmt::Debug;

use glam::DVec2;

use crate::any::AsAny;
use crate::error::{FieldError, Result};
use crate::rng::SimRng;
use crate::world::World;

/// Accepts or rejects a trial position (Monte Carlo).
///
/// Contract: called right after [`crate::MoveProposal::propose`] with the
/// particle still at `from`; returns whether it moves to `to`. The world is
/// not changed by the rule; the dynamics applies the move.
#[typetag::serde(tag = "type")]
pub trait AcceptanceRule: AsAny + Debug + Send + Sync + dyn_clone::DynClone {
    /// Whether particle `i` moves from `from` to `to`.
    fn accept(&mut self, i: usize, from: DVec2, to: DVec2, world: &World, rng: &mut SimRng)
    -> bool;

    /// [`AcceptanceRule::accept`] given also `cell`, the raw grid
    /// coordinates of `to` ([`crate::grid::CellGrid::raw_coords`]), which the
    /// Monte Carlo loop has computed anyway and reuses to move the particle.
    /// The default ignores them; a rule that queries the grid at `to` may
    /// pass them on ([`World::overlaps_at`]) instead of computing them again.
    #[inline(always)]
    fn accept_at(
        &mut self,
        i: usize,
        from: DVec2,
        to: DVec2,
        _cell: (i32, i32),
        world: &World,
        rng: &mut SimRng,
    ) -> bool {
        self.accept(i, from, to, world, rng)
    }

    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Called once per replica before the first step. Any state the rule
    /// keeps must be derived here: checkpoints do not save it.
    fn setup(&mut self, _world: &World) -> Result<()> {
        Ok(())
    }

    /// Whether accepted positions never overlap anything (`--check` then
    /// scans for overlaps). Default: yes.
    fn hard_core(&self) -> bool {
        true
    }
}

dyn_clone::clone_trait_object!(AcceptanceRule);
