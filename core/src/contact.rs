//! Contact laws between soft discs (molecular dynamics).

use std::fmt::Debug;

use crate::error::FieldError;

/// The normal force between two touching discs.
///
/// Contract: for discs `i`, `j` with contact diameter `d_ij = (d_i + d_j)/2`,
/// overlap `delta = d_ij - r_ij > 0`, and normal relative velocity
/// `v_n = (v_i - v_j) · n` with `n` the unit vector from `j` to `i`
/// (negative while they approach), return the force on `i` along `n`
/// (positive: repulsive); `j` gets the opposite. `damping_scale` multiplies
/// the dissipative part (1 between discs; a boundary's
/// [`crate::Boundary::damping`] against it).
///
/// Fixed objects act as a mirror image of the disc (SPEC §3): the engine
/// calls the law with the image's overlap `2 delta`, `d_ij = d_i` and
/// `v_n = 2 v_i · n`. Called for every touching pair every step: keep it
/// lean, and register it with `discflow_models::molecular_dynamics_kernel!`
/// so that it is inlined into the force loop.
///
/// ```
/// use discflow_core::ContactLaw;
/// use serde::{Deserialize, Serialize};
///
/// /// A Hertzian spring, `k δ^{3/2} / d_ij²`, with normal damping.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// #[serde(deny_unknown_fields)]
/// struct Hertz { stiffness: f64, damping: f64 }
///
/// #[typetag::serde]
/// impl ContactLaw for Hertz {
///     fn normal_force(&self, delta: f64, d_ij: f64, v_n: f64, damping_scale: f64) -> f64 {
///         self.stiffness * delta.powf(1.5) / (d_ij * d_ij) - self.damping * damping_scale * v_n
///     }
/// }
///
/// let law = Hertz { stiffness: 1.0, damping: 0.0 };
/// assert!((law.normal_force(0.04, 1.0, 0.0, 1.0) - 0.008).abs() < 1e-15);
/// assert!(law.normal_force(0.04, 1.0, -1.0, 1.0) == law.normal_force(0.04, 1.0, 0.0, 1.0));
/// ```
#[typetag::serde(tag = "type")]
pub trait ContactLaw: Debug + Send + Sync + dyn_clone::DynClone {
    /// Force on `i` along `n`.
    fn normal_force(&self, delta: f64, d_ij: f64, v_n: f64, damping_scale: f64) -> f64;

    /// Duration of a head-on contact between two discs of mass `mass` and
    /// diameter `d` (used to check that `dt` resolves contacts).
    fn contact_time(&self, mass: f64, d: f64) -> Option<f64> {
        let _ = (mass, d);
        None
    }

    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// The law's linear spring `k_n` (force per unit overlap) and normal
    /// dashpot `b_n` (force per unit speed) between two discs of contact
    /// diameter `d_ij`, if it has them: what a friction law scales its
    /// tangential spring and dashpot from ([`crate::FrictionLaw`]).
    /// Default: none (the law cannot take a friction law that needs them).
    fn stiffness_and_damping(&self, d_ij: f64) -> Option<crate::NormalSpring> {
        let _ = d_ij;
        None
    }
}

dyn_clone::clone_trait_object!(ContactLaw);
