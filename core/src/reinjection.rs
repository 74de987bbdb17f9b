//! Where particles that left come back.

use std::fmt::Debug;

use glam::DVec2;

use crate::error::FieldError;
use crate::rng::SimRng;
use crate::scene::Scene;
use crate::world::World;

/// Puts a particle that left back into the system, keeping `N` constant.
///
/// Contract: [`Reinjection::reinject`] is called for particle `i` right
/// after it left (it is still at its exit position, and still in the grid)
/// and, while it waits outside, again at the start of later steps. It
/// returns where the particle re-enters, or `None` when there is no room
/// now; it must not return a position that overlaps anything if the model
/// is hard-core (check with [`World::overlaps`]). Randomness comes from
/// `rng` only; any state is derived in [`Reinjection::setup`] (checkpoints
/// do not save it).
///
/// ```
/// use discflow_core::{DVec2, FieldError, Reinjection, Scene, SimRng, World};
/// use serde::{Deserialize, Serialize};
///
/// /// Back in at the middle of the top border, or wait.
/// #[derive(Debug, Clone, Default, Serialize, Deserialize)]
/// struct TopCentre {
///     #[serde(skip)]
///     spot: Option<DVec2>,
/// }
///
/// #[typetag::serde]
/// impl Reinjection for TopCentre {
///     fn setup(&mut self, scene: &Scene) -> Result<(), FieldError> {
///         let c = scene.container().ok_or_else(|| FieldError::new("", "needs a container"))?;
///         self.spot = Some(DVec2::new(c.centre_x, c.top));
///         Ok(())
///     }
///     fn reinject(&mut self, i: usize, world: &World, _rng: &mut SimRng) -> Option<DVec2> {
///         let p = self.spot? - DVec2::new(0.0, world.particles().radius[i]);
///         (!world.overlaps(i, p)).then_some(p)
///     }
/// }
/// # let _ = TopCentre::default();
/// ```
#[typetag::serde(tag = "type")]
pub trait Reinjection: Debug + Send + Sync + dyn_clone::DynClone {
    /// Called once per replica, before the first step, with the geometry
    /// (for example to read the container's top border).
    fn setup(&mut self, _scene: &Scene) -> Result<(), FieldError> {
        Ok(())
    }

    /// Where particle `i` re-enters, or `None` if it has to wait.
    fn reinject(&mut self, i: usize, world: &World, rng: &mut SimRng) -> Option<DVec2>;

    /// Whether the last `None` of [`Reinjection::reinject`] means that no
    /// particle can come back until the world changes (the room it draws
    /// from is full), rather than that this particle's draws failed. The
    /// waiting particles are then not tried again in the same round: they
    /// would all be refused. Only a rule whose refusal depends neither on
    /// the particle nor on random draws may say so. Default: `false`.
    fn refusal_is_for_all(&self) -> bool {
        false
    }

    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }
}

dyn_clone::clone_trait_object!(Reinjection);
