//! Models: how the world advances.

use std::fmt::Debug;

use crate::clock::Clock;
use crate::error::{Error, FieldError, Result};
use crate::event::Events;
use crate::recycler::Recycler;
use crate::rng::SimRng;
use crate::world::World;

/// What kind of model a [`Model`] is, for the tools that present its
/// results (the command line, the figures, the benchmark).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ModelInfo {
    /// One unit of model time, for flow rates: "cycle", "time unit".
    pub time_unit: &'static str,
    /// One step, plural, for counts of steps: "cycles", "time steps".
    pub steps: &'static str,
    /// The work of one particle in one step, plural, for throughputs:
    /// "trial moves", "particle-steps".
    pub work: &'static str,
    /// Whether particles carry velocities (snapshots colour them by speed).
    pub inertial: bool,
    /// Whether particles sit on the sites of a lattice ([`Model::sites`]),
    /// one at most on each, rather than anywhere as discs.
    pub on_sites: bool,
    /// On sites: whether particles hopped by something other than the
    /// model (a perturbation) to any open, empty site leave a state the
    /// model allows — true where exclusion is its only constraint on a
    /// state, false where its excluded volume depends on more (the
    /// compaction model's orientations).
    pub free_hops: bool,
    /// The field of the model table that holds its time step (`"dt"`), for
    /// tools that warm a system up with a coarser one; `None` for a fixed
    /// step such as a Monte Carlo cycle.
    pub time_step: Option<&'static str>,
    /// Type name of the placement used when the scenario names none.
    pub default_placement: &'static str,
    /// Type name of the reinjection used when the scenario names none.
    pub default_reinjection: &'static str,
}

impl ModelInfo {
    /// What its particles are called in messages: "particles" on sites,
    /// "discs" otherwise.
    pub fn particles(&self) -> &'static str {
        if self.on_sites { "particles" } else { "discs" }
    }
}

/// A model as written in a scenario file (`[model] type = "MonteCarlo"`):
/// configuration that builds the per-replica [`Dynamics`].
///
/// Contract: [`Model::build`] is called once per replica with the placed
/// world; [`Model::clock`] says how its time advances, and for a fixed
/// clock [`Model::steps`] converts every duration of the scenario
/// (`run.warmup`, `run.measure`, an observer's `every`, ...) from model
/// time into steps; [`Model::info`] says how to present its results.
///
/// ```
/// use discflow_core::{Clock, Dynamics, Events, Model, ModelInfo, Recycler, Result, SimRng, World};
/// use serde::{Deserialize, Serialize};
///
/// /// Nothing moves, ever: a model for testing observers.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// struct Frozen;
///
/// struct FrozenDynamics;
/// impl Dynamics for FrozenDynamics {
///     fn step(&mut self, _: &mut World, _: &mut SimRng, _: &mut Events) -> Result<f64> {
///         Ok(1.0) // one step of model time
///     }
/// }
///
/// #[typetag::serde]
/// impl Model for Frozen {
///     fn info(&self) -> ModelInfo {
///         ModelInfo {
///             time_unit: "step", steps: "steps", work: "particle-steps", inertial: false, on_sites: false, free_hops: false,
///             time_step: None, default_placement: "RandomSequential", default_reinjection: "TopWindow",
///         }
///     }
///     fn steps(&self, duration: f64) -> Result<u64, String> {
///         (duration >= 0.0 && duration.fract() == 0.0).then_some(duration as u64)
///             .ok_or_else(|| format!("expected a whole number of steps, got {duration}"))
///     }
///     fn clock(&self) -> Clock { Clock::Fixed(1.0) }
///     fn build(&self, _: &World, _: Recycler) -> Result<Box<dyn Dynamics>> {
///         Ok(Box::new(FrozenDynamics))
///     }
/// }
///
/// assert_eq!(Frozen.steps(20.0), Ok(20));
/// ```
#[typetag::serde(tag = "type")]
pub trait Model: Debug + Send + Sync + dyn_clone::DynClone {
    /// Checks the fields; the error names the field (`"proposal.sigma"`).
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Checks the model against the particles it will move: `kinds` holds
    /// each `[[particles]]` group's diameter and mass. The error names the
    /// field (`"dt"`). Default: any particles.
    fn validate_for_particles(&self, _kinds: &[(f64, f64)]) -> Result<(), FieldError> {
        Ok(())
    }

    /// What kind of model this is.
    fn info(&self) -> ModelInfo;

    /// How its time advances: a fixed step (1 cycle, `dt`) or what each
    /// step reports ([`crate::clock`]).
    fn clock(&self) -> Clock;

    /// For a fixed clock, the number of steps in `duration` of model time:
    /// cycles for Monte Carlo, `duration / dt` for MD. The error says what
    /// was expected (the caller adds the field). Not asked of a model with
    /// a variable clock, whose durations stay model time. Default: a
    /// duration that is a whole number of steps, to one part in 10⁶.
    fn steps(&self, duration: f64) -> Result<u64, String> {
        let Clock::Fixed(step) = self.clock() else {
            return Err("this model's steps are not of one length".to_string());
        };
        let steps = duration / step;
        let whole = steps.round();
        if duration.is_finite() && duration >= 0.0 && (steps - whole).abs() <= 1e-6 * whole.max(1.0)
        {
            Ok(whole as u64)
        } else {
            Err(format!(
                "expected a multiple of the model's step {step} (>= 0), got {duration}"
            ))
        }
    }

    /// The per-particle columns this model keeps beside the shared ones
    /// ([`crate::columns`]): created zeroed with the particles, kept by
    /// checkpoints, written to trajectories and read by observers by name.
    /// Default: none.
    fn columns(&self) -> Vec<crate::columns::ColumnSpec> {
        Vec::new()
    }

    /// The sites of a lattice model, rasterised from the scene's boundaries
    /// once per scenario (`exit` says which sites are exits); its replicas'
    /// worlds then index particles on them ([`crate::sites`]). `None` (the
    /// default): a model of discs, indexed in a cell grid. The error names
    /// the field.
    fn sites(
        &self,
        _scene: &crate::scene::Scene,
        _exit: &crate::exit::ExitRule,
    ) -> Result<Option<std::sync::Arc<dyn crate::sites::SiteSet>>, FieldError> {
        Ok(None)
    }

    /// Side of the scene's cells for discs up to `max_diameter`: the cells
    /// of the neighbour grid, at least `max_diameter` (the loader makes
    /// sure). A model on sites has no neighbour grid; its cells only list
    /// the boundary pieces near each point, and may be smaller.
    fn cell_size(&self, max_diameter: f64) -> f64 {
        max_diameter
    }

    /// Notes on how this model will run, for `discflow check`: for example
    /// that its plugins run through virtual calls for want of a registered
    /// kernel. Default: none.
    fn notes(&self) -> Vec<String> {
        Vec::new()
    }

    /// Builds the dynamics of one replica. `recycler` handles the exit and
    /// reinjection of the scenario ([`Recycler::closed`] when nothing can
    /// leave); the dynamics calls it for every particle that leaves.
    fn build(&self, world: &World, recycler: Recycler) -> Result<Box<dyn Dynamics>>;
}

dyn_clone::clone_trait_object!(Model);

/// One replica's running model: the only thing that changes the world
/// during a run.
///
/// Contract: [`Dynamics::step`] advances the world by one step (one
/// position-update cycle, one time step, one event of a continuous-time
/// model), keeps the world's invariants (see [`World`]), pushes every
/// egress, reentry and waiting particle into `events`, which the engine has
/// cleared (the [`Recycler`] does both for particles that leave), and
/// returns the model time it advanced: its model's fixed step, or what the
/// step took for a model with a variable clock ([`Model::clock`]).
/// Randomness comes from `rng` only.
///
/// ```
/// use discflow_core::{Dynamics, Events, Result, SimRng, World};
///
/// /// Every active disc drifts right by `dx` each step, overlaps or not.
/// struct Drift { dx: f64 }
///
/// impl Dynamics for Drift {
///     fn step(&mut self, world: &mut World, _rng: &mut SimRng, _events: &mut Events) -> Result<f64> {
///         for i in 0..world.len() {
///             if world.particles().state[i] == discflow_core::ParticleState::Active {
///                 let p = world.position(i);
///                 world.move_to(i, p + discflow_core::DVec2::new(self.dx, 0.0));
///             }
///         }
///         Ok(1.0)
///     }
/// }
/// # let _ = Drift { dx: 0.1 };
/// ```
pub trait Dynamics: Send {
    /// Called once before the first step.
    fn setup(&mut self, _world: &mut World, _rng: &mut SimRng) -> Result<()> {
        Ok(())
    }

    /// Advances one step; the model time it advanced.
    fn step(&mut self, world: &mut World, rng: &mut SimRng, events: &mut Events) -> Result<f64>;

    /// Called after something other than the dynamics moved particles
    /// between two steps (a perturbation of `[unclog]`; a monitor that
    /// says [`crate::monitor::Verdict::perturbed`]), before the next step or
    /// the end of the window: rebuild whatever the dynamics keep that is derived from the
    /// world's positions or sites (an index of which particle is on which
    /// site, say). The default does nothing, which is right for dynamics
    /// that read the world afresh at every step.
    fn world_changed(&mut self, _world: &World) -> Result<()> {
        Ok(())
    }

    /// Whether discs never overlap each other or a boundary (hard-core
    /// Monte Carlo); `discflow run --check` then scans for overlaps.
    /// Default: no.
    fn hard_core(&self) -> bool {
        false
    }

    /// Heap memory held by the dynamics (for `discflow bench`).
    fn heap_bytes(&self) -> usize {
        0
    }

    /// The per-replica state a checkpoint needs to continue this replica
    /// exactly (step counters, queues, permutations, force caches...):
    /// everything not in the world and not rebuilt by [`Dynamics::setup`].
    /// The default says that this model cannot be checkpointed.
    fn save_state(&self) -> Result<serde_json::Value> {
        Err(Error::Run {
            step: 0,
            message:
                "this model cannot save checkpoints (its dynamics do not implement save_state)"
                    .to_string(),
        })
    }

    /// Restores what [`Dynamics::save_state`] saved, after [`Dynamics::setup`]
    /// on the restored world.
    fn restore_state(&mut self, _world: &World, _state: serde_json::Value) -> Result<()> {
        Err(Error::Run {
            step: 0,
            message: "this model cannot restore checkpoints".to_string(),
        })
    }
}
