//! Friction laws between rotating soft discs (molecular dynamics): the
//! tangential part of a contact, and optionally a resistance to rolling.

use std::fmt::Debug;

use crate::error::FieldError;

/// The normal law's linear spring and dashpot at one contact, what a
/// friction law scales its own from: `k_n` and `b_n` of
/// [`crate::ContactLaw::stiffness_and_damping`] between two discs, and the
/// mirror image's (`2 k_n(d_i)`, `2 b_n` times the boundary's damping
/// factor) against a fixed object.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalSpring {
    /// `k_n`: force per unit overlap.
    pub stiffness: f64,
    /// `b_n`: force per unit normal speed.
    pub damping: f64,
}

/// The tangential force of a contact, with a per-contact history.
///
/// Contract: at a touching contact with unit normal `n` (from `j` to `i`)
/// and tangent `t = ẑ × n`, the engine passes the slip speed
/// `v_t = (v_i − v_j)·t − (r_i ω_i + r_j ω_j)` (of `i` against `j` at the
/// contact point; a fixed object has `v_j = ω_j = 0`), the normal force
/// `f_n` of the contact law (elastic and damped), the normal law's spring
/// and dashpot there, the time step, and the contact's history values,
/// which start at 0 when the contact forms and are dropped when it opens.
/// The law returns the force on `i` along `t` (`j` gets the opposite) and
/// updates the history. The torque on each disc is then `−r F_t` about
/// its centre.
///
/// At the first force evaluation of a run `dt` is 0: the contacts are
/// measured, not advanced.
///
/// ```
/// use discflow_core::friction::{FrictionLaw, NormalSpring};
/// use serde::{Deserialize, Serialize};
///
/// /// Coulomb friction regularised by a viscous slope, without history.
/// #[derive(Debug, Clone, Serialize, Deserialize)]
/// struct ViscousCoulomb { mu: f64, slope: f64 }
///
/// #[typetag::serde]
/// impl FrictionLaw for ViscousCoulomb {
///     fn tangential_force(&self, _: &mut [f64; 2], v_t: f64, f_n: f64, _: NormalSpring, _: f64) -> f64 {
///         (-self.slope * v_t).clamp(-self.mu * f_n.abs(), self.mu * f_n.abs())
///     }
/// }
///
/// let law = ViscousCoulomb { mu: 0.5, slope: 10.0 };
/// let k = NormalSpring { stiffness: 1.0, damping: 0.0 };
/// assert_eq!(law.tangential_force(&mut [0.0; 2], 1.0, 2.0, k, 0.01), -1.0);
/// ```
#[typetag::serde(tag = "type")]
pub trait FrictionLaw: Debug + Send + Sync + dyn_clone::DynClone {
    /// The force on `i` along `t`; `history` is the contact's.
    fn tangential_force(
        &self,
        history: &mut [f64; 2],
        v_t: f64,
        f_n: f64,
        normal: NormalSpring,
        dt: f64,
    ) -> f64;

    /// Whether the law resists rolling ([`FrictionLaw::rolling_force`]).
    fn resists_rolling(&self) -> bool {
        false
    }

    /// The rolling-resistance force of a contact whose rolling speed is
    /// `v_r = R (ω_i − ω_j)`, `R = r_i r_j / (r_i + r_j)` (`r_i` against a
    /// fixed object): the torque on `i` is `R F_r` and on `j` `−R F_r`.
    /// Called after [`FrictionLaw::tangential_force`] with the same
    /// history. Default: none.
    fn rolling_force(
        &self,
        history: &mut [f64; 2],
        v_r: f64,
        f_n: f64,
        normal: NormalSpring,
        dt: f64,
    ) -> f64 {
        let _ = (history, v_r, f_n, normal, dt);
        0.0
    }

    /// Checks the fields; the error names the field.
    fn validate(&self) -> Result<(), FieldError> {
        Ok(())
    }

    /// Whether the law needs the normal law's linear spring
    /// ([`crate::ContactLaw::stiffness_and_damping`]) to scale its own.
    fn needs_normal_spring(&self) -> bool {
        true
    }

    /// Half the period of the law's stiffest spring (tangential or
    /// rolling) between two stuck discs of mass `mass` and diameter `d`
    /// whose normal spring is `normal`, as
    /// [`crate::ContactLaw::contact_time`] is for the normal one (for the
    /// time-step check). Default: none.
    fn tangential_time(&self, mass: f64, d: f64, normal: NormalSpring) -> Option<f64> {
        let _ = (mass, d, normal);
        None
    }
}

dyn_clone::clone_trait_object!(FrictionLaw);
