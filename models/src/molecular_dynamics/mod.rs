//! Soft-disc molecular dynamics (SPEC §3), frictionless or with a friction
//! law and rotation: the configuration ([`MolecularDynamics`]), the
//! velocity-Verlet integrator ([`MdDynamics`]), what turns the discs
//! ([`Spin`]: [`NoSpin`], [`Rotation`]) and the registry of integrators
//! compiled for a contact law ([`MdKernel`],
//! [`crate::molecular_dynamics_kernel!`]).

mod awake;
mod drift;
mod forces;
mod integrator;
mod kernel;
mod pair_forces;
pub mod rotation;
mod spin;

pub use forces::{Fixed, ForceScratch};
pub use integrator::{MdDynamics, brute_force_accelerations, list_accelerations};
pub use kernel::MdKernel;
pub use rotation::Rotation;
pub use spin::{NoSpin, Spin};

use discflow_core::columns::ColumnSpec;
use discflow_core::error::{non_negative, positive};
use discflow_core::{
    Clock, ContactLaw, Dynamics, FieldError, FrictionLaw, Model, ModelInfo, PluginInfo, PluginKind,
    Recycler, Result, World, inventory,
};
use serde::{Deserialize, Serialize};

/// Newton's equations, integrated with velocity Verlet at step `dt`,
/// under gravity `−m g ŷ`, with a contact law between touching discs and
/// the mirror-image law against walls and obstacles.
///
/// Without `friction` the discs do not turn (the paper's model). With a
/// friction law ([`discflow_core::FrictionLaw`], the built-in
/// [`crate::CundallStrack`]) they are uniform discs (`I = m d²/8`) that
/// turn under the torques of the tangential forces; their angular
/// velocities and angles are the model's columns `omega` and `angle`, and
/// each contact keeps its history from the step it forms to the step it
/// opens ([`rotation`]).
///
/// Neighbours come from a Verlet list with a skin, rebuilt when a particle
/// has moved half the skin (or one was reinjected). `run.warmup`,
/// `run.measure`, `run.clog_time` and every observer's `every` are in time
/// units. A contact law registered with [`crate::molecular_dynamics_kernel!`]
/// (the built-in one is) is inlined into the force loop.
///
/// ```toml
/// [model]
/// type = "MolecularDynamics"
/// dt = 0.001
/// gravity = 1e-4
/// contact = { type = "LinearSpringDashpot", stiffness = 1.0, damping = 0.5 }
/// friction = { type = "CundallStrack", mu = 0.5 }   # optional
/// skin = 0.3   # optional
/// parallel_from = 16384   # optional: one replica on all threads from this N
/// ```
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MolecularDynamics {
    /// Time step.
    pub dt: f64,
    /// Gravitational acceleration `g`.
    pub gravity: f64,
    /// The contact law.
    pub contact: Box<dyn ContactLaw>,
    /// The friction law, if the discs have friction (and then rotate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub friction: Option<Box<dyn FrictionLaw>>,
    /// Verlet-list skin (units of d).
    #[serde(default = "default_skin")]
    pub skin: f64,
    /// From how many particles one replica's steps are split over all
    /// threads of the pool it runs in (the force loop, the kicks and drift,
    /// the list builds). The results are the same bits either way; only
    /// the speed changes.
    #[serde(
        default = "default_parallel_from",
        skip_serializing_if = "is_default_parallel_from"
    )]
    pub parallel_from: usize,
}

fn default_skin() -> f64 {
    0.3
}

/// Below this a step is too short (about 0.4 ms) for splitting to pay.
pub const PARALLEL_FROM: usize = 16_384;

fn default_parallel_from() -> usize {
    PARALLEL_FROM
}

fn is_default_parallel_from(n: &usize) -> bool {
    *n == PARALLEL_FROM
}

#[typetag::serde]
impl Model for MolecularDynamics {
    fn validate(&self) -> Result<(), FieldError> {
        positive("dt", self.dt)?;
        non_negative("gravity", self.gravity)?;
        positive("skin", self.skin)?;
        self.contact.validate().map_err(|e| e.within("contact"))?;
        if let Some(f) = &self.friction {
            f.validate().map_err(|e| e.within("friction"))?;
            if f.needs_normal_spring() && self.contact.stiffness_and_damping(1.0).is_none() {
                return Err(FieldError::new(
                    "friction",
                    format!(
                        "{} scales its springs from the contact law's linear spring, and {} has none (ContactLaw::stiffness_and_damping); use LinearSpringDashpot",
                        f.typetag_name(),
                        self.contact.typetag_name()
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Velocity Verlet is unstable for a linear spring of angular frequency
    /// `ω` once `dt ≥ 2/ω`: every contact then gains energy and the run
    /// blows up. The stiffest contact is between the two kinds of disc
    /// (or a disc and a wall, its mirror image) with the shortest contact
    /// time `t_c = π/ω`; a `dt` from `2 t_c/π` up is refused.
    fn validate_for_particles(&self, kinds: &[(f64, f64)]) -> Result<(), FieldError> {
        let (mut shortest, mut tangential_shortest) = (f64::INFINITY, false);
        for (a, &(da, ma)) in kinds.iter().enumerate() {
            for &(db, mb) in &kinds[a..] {
                // two discs of reduced mass mu: as two equal ones of mass 2 mu
                let two_mu = 2.0 * ma * mb / (ma + mb);
                let d = 0.5 * (da + db);
                if let Some(t) = self.contact.contact_time(two_mu, d) {
                    shortest = shortest.min(t);
                }
                let spring = self.contact.stiffness_and_damping(d);
                let tangential = self
                    .friction
                    .as_ref()
                    .zip(spring)
                    .and_then(|(f, k)| f.tangential_time(two_mu, d, k));
                if let Some(t) = tangential.filter(|&t| t < shortest) {
                    (shortest, tangential_shortest) = (t, true);
                }
            }
        }
        let largest = 2.0 * shortest / std::f64::consts::PI;
        if shortest.is_finite() && self.dt >= largest {
            let what = if tangential_shortest {
                format!(
                    "the friction law: its stiffest tangential spring swings through half a period in {shortest:.4} time units"
                )
            } else {
                format!("the contact law: the stiffest contact lasts {shortest:.4} time units")
            };
            return Err(FieldError::new(
                "dt",
                format!(
                    "{} is too large for {what}, and velocity Verlet is unstable from dt = {largest:.4}; choose dt well below that (a twentieth of a contact is {:.4})",
                    self.dt,
                    shortest / 20.0
                ),
            ));
        }
        Ok(())
    }

    fn steps(&self, duration: f64) -> Result<u64, String> {
        let steps = duration / self.dt;
        let whole = steps.round();
        if duration.is_finite() && duration >= 0.0 && (steps - whole).abs() <= 1e-6 * whole.max(1.0)
        {
            Ok(whole as u64)
        } else {
            Err(format!(
                "molecular dynamics counts time: expected a multiple of dt = {} (>= 0), got {duration}",
                self.dt
            ))
        }
    }

    fn clock(&self) -> Clock {
        Clock::Fixed(self.dt)
    }

    fn columns(&self) -> Vec<ColumnSpec> {
        match self.friction {
            Some(_) => rotation::COLUMNS.to_vec(),
            None => Vec::new(),
        }
    }

    fn info(&self) -> ModelInfo {
        ModelInfo {
            time_unit: "time unit",
            steps: "time steps",
            work: "particle-steps",
            inertial: true,
            on_sites: false,
            free_hops: false,
            time_step: Some("dt"),
            default_placement: "Lattice",
            default_reinjection: "ShiftUp",
        }
    }

    fn cell_size(&self, max_diameter: f64) -> f64 {
        max_diameter + self.skin
    }

    fn build(&self, _world: &World, recycler: Recycler) -> Result<Box<dyn Dynamics>> {
        Ok(kernel::build(self, recycler))
    }

    fn notes(&self) -> Vec<String> {
        if self.is_compiled() {
            return Vec::new();
        }
        let c = self.contact.typetag_name();
        vec![format!(
            "the contact law {c} has no compiled kernel: it runs through a virtual call per contact; \
             register it with `discflow_models::molecular_dynamics_kernel!({c});` in the crate that defines it"
        )]
    }
}

impl MolecularDynamics {
    /// Whether a registered kernel inlines this contact law
    /// ([`crate::molecular_dynamics_kernel!`]).
    pub fn is_compiled(&self) -> bool {
        kernel::registered(self)
    }
}

inventory::submit! {
    PluginInfo {
        kind: PluginKind::Model,
        name: "MolecularDynamics",
        summary: "soft discs: velocity Verlet, gravity, contact law, Verlet list; with a friction law, rotation (SPEC §3)",
        example: "type = \"MolecularDynamics\"\ndt = 0.001\ngravity = 1e-4\ncontact = { type = \"LinearSpringDashpot\", stiffness = 1.0, damping = 0.5 }\nfriction = { type = \"CundallStrack\", mu = 0.5 }   # optional: discs with friction rotate\nskin = 0.3   # optional: Verlet-list skin\nparallel_from = 16384   # optional: one replica on all threads from this N",
    }
}
