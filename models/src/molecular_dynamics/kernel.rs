//! Integrators compiled for a registered contact law: the same scheme as
//! the Monte Carlo kernels ([`crate::monte_carlo::MonteCarloKernel`]), for
//! the one plugin in the MD force loop.

use discflow_core::{ContactLaw, Dynamics, Recycler, inventory};
use serde::de::DeserializeOwned;

use super::{MdDynamics, MolecularDynamics, Rotation};
use crate::kernel::{Kernel, compiled, concrete};
use crate::{CundallStrack, LinearSpringDashpot};
use discflow_core::FrictionLaw;

/// A registered contact law: builds its monomorphised integrator when a
/// scenario's law is of its type. Register one with
/// [`crate::molecular_dynamics_kernel!`].
pub struct MdKernel {
    build: fn(&MolecularDynamics, &Recycler) -> Option<Box<dyn Dynamics>>,
}

inventory::collect!(MdKernel);

impl MdKernel {
    /// The kernel of `C` (what [`crate::molecular_dynamics_kernel!`] submits).
    pub const fn of<C: ContactLaw + DeserializeOwned + 'static>() -> Self {
        Self {
            build: build_law::<C>,
        }
    }
}

impl Kernel for MdKernel {
    type Model = MolecularDynamics;
    fn build(&self, model: &MolecularDynamics, recycler: &Recycler) -> Option<Box<dyn Dynamics>> {
        (self.build)(model, recycler)
    }
}

fn build_law<C: ContactLaw + DeserializeOwned + 'static>(
    model: &MolecularDynamics,
    recycler: &Recycler,
) -> Option<Box<dyn Dynamics>> {
    let c = &*model.contact;
    let law: C = concrete(c, c.typetag_name(), C::typetag_name)?;
    Some(with_friction(Box::new(law), model, recycler.clone()))
}

/// The integrator of `model` with the contact law `law`: discs that do not
/// turn, or that turn under the built-in friction law (inlined) or another
/// one (through a virtual call per contact).
fn with_friction<C: ?Sized + ContactLaw + 'static>(
    law: Box<C>,
    model: &MolecularDynamics,
    recycler: Recycler,
) -> Box<dyn Dynamics> {
    let Some(friction) = &model.friction else {
        return Box::new(MdDynamics::new(law, model, recycler));
    };
    let name = friction.typetag_name();
    match concrete::<CundallStrack>(&**friction, name, CundallStrack::typetag_name) {
        Some(cs) => Box::new(MdDynamics::turning(
            law,
            Rotation::new(Box::new(cs)),
            model,
            recycler,
        )),
        None => Box::new(MdDynamics::turning(
            law,
            Rotation::<dyn FrictionLaw>::new(friction.clone()),
            model,
            recycler,
        )),
    }
}

/// Whether a registered kernel inlines `model`'s law.
pub(super) fn registered(model: &MolecularDynamics) -> bool {
    compiled::<MdKernel>(model, &Recycler::closed()).is_some()
}

/// The integrator of `model`: a registered kernel's, or the one over the
/// trait object.
pub(super) fn build(model: &MolecularDynamics, recycler: Recycler) -> Box<dyn Dynamics> {
    if let Some(dynamics) = compiled::<MdKernel>(model, &recycler) {
        return dynamics;
    }
    with_friction::<dyn ContactLaw>(model.contact.clone(), model, recycler)
}

/// Registers the MD integrator compiled for a contact law, so that its
/// force is inlined into the pair loop (see [`crate::monte_carlo_kernel!`]
/// for the same on the Monte Carlo side):
///
/// ```
/// # use discflow_core::ContactLaw;
/// # use serde::{Deserialize, Serialize};
/// # #[derive(Debug, Clone, Serialize, Deserialize)]
/// # struct Hertzian { stiffness: f64 }
/// # #[typetag::serde]
/// # impl ContactLaw for Hertzian {
/// #     fn normal_force(&self, delta: f64, d: f64, _vn: f64, _s: f64) -> f64 {
/// #         self.stiffness / (d * d) * delta.powf(1.5)
/// #     }
/// # }
/// discflow_models::molecular_dynamics_kernel!(Hertzian);
/// ```
#[macro_export]
macro_rules! molecular_dynamics_kernel {
    ($contact:ty) => {
        $crate::inventory::submit! {
            $crate::MdKernel::of::<$contact>()
        }
    };
}

crate::molecular_dynamics_kernel!(LinearSpringDashpot);
