//! Monomorphised Monte Carlo cycles for registered (proposal, acceptance)
//! pairs.
//!
//! A scenario file gives the proposal and the acceptance rule as trait
//! objects. For the pairs registered with [`crate::monte_carlo_kernel!`] —
//! the built-in ones below, or a user's in their own crate — the cycle is
//! compiled for the concrete types, so the proposal and the rule inline into
//! the loop; the plugins are rebuilt from their configuration
//! ([`registry::rebuild`]), once per replica, with no downcast. Any other
//! pair runs through the same loop over the trait objects.

use discflow_core::{AcceptanceRule, Dynamics, MoveProposal, Recycler, inventory};
use serde::de::DeserializeOwned;

use super::{MonteCarlo, MonteCarloDynamics};
use crate::kernel::{Kernel, compiled, concrete};
use crate::{GaussianTetris, HardCore, UniformDisc};

/// A registered (proposal, acceptance) pair: builds its monomorphised
/// cycle when a scenario's pair is of its types. Register one with
/// [`crate::monte_carlo_kernel!`].
pub struct MonteCarloKernel {
    build: fn(&MonteCarlo, &Recycler) -> Option<Box<dyn Dynamics>>,
}

inventory::collect!(MonteCarloKernel);

impl MonteCarloKernel {
    /// The kernel of `P` and `A` (what [`crate::monte_carlo_kernel!`] submits).
    pub const fn of<P, A>() -> Self
    where
        P: MoveProposal + DeserializeOwned + 'static,
        A: AcceptanceRule + DeserializeOwned + 'static,
    {
        Self {
            build: build_pair::<P, A>,
        }
    }
}

impl Kernel for MonteCarloKernel {
    type Model = MonteCarlo;
    fn build(&self, model: &MonteCarlo, recycler: &Recycler) -> Option<Box<dyn Dynamics>> {
        (self.build)(model, recycler)
    }
}

/// The cycle for `P` and `A`, if the model's plugins are of those types.
fn build_pair<P, A>(model: &MonteCarlo, recycler: &Recycler) -> Option<Box<dyn Dynamics>>
where
    P: MoveProposal + DeserializeOwned + 'static,
    A: AcceptanceRule + DeserializeOwned + 'static,
{
    let (p, a) = (&*model.proposal, &*model.acceptance);
    let proposal: P = concrete(p, p.typetag_name(), P::typetag_name)?;
    let acceptance: A = concrete(a, a.typetag_name(), A::typetag_name)?;
    Some(Box::new(MonteCarloDynamics::new(
        Box::new(proposal),
        Box::new(acceptance),
        recycler.clone(),
    )))
}

/// Whether a registered kernel runs `model`'s pair.
pub(super) fn registered(model: &MonteCarlo) -> bool {
    compiled::<MonteCarloKernel>(model, &Recycler::closed()).is_some()
}

/// The cycle of `model`: a registered kernel's, or the one over trait objects.
pub(super) fn build(model: &MonteCarlo, recycler: Recycler) -> Box<dyn Dynamics> {
    if let Some(dynamics) = compiled::<MonteCarloKernel>(model, &recycler) {
        return dynamics;
    }
    Box::new(
        MonteCarloDynamics::<dyn MoveProposal, dyn AcceptanceRule>::new(
            model.proposal.clone(),
            model.acceptance.clone(),
            recycler,
        ),
    )
}

/// Registers the Monte Carlo cycle compiled for a (proposal, acceptance)
/// pair, so that scenarios naming that pair run it at the speed of the
/// built-in plugins. One line in the crate that defines the plugins (or
/// any crate linked into the program):
///
/// ```
/// # use discflow_core::{DVec2, MoveProposal, SimRng, World};
/// # use serde::{Deserialize, Serialize};
/// # #[derive(Debug, Clone, Serialize, Deserialize)]
/// # struct Sideways { step: f64 }
/// # #[typetag::serde]
/// # impl MoveProposal for Sideways {
/// #     fn propose(&mut self, _: usize, _: &World, _: &mut SimRng) -> DVec2 { DVec2::new(self.step, 0.0) }
/// # }
/// discflow_models::monte_carlo_kernel!(Sideways, discflow_models::HardCore);
/// ```
///
/// Both types must be the ones a scenario names (`type = "Sideways"`); an
/// unregistered pair still runs, through virtual calls. The kernel rebuilds
/// the plugins from their configuration, so every field a scenario sets
/// must be serialised (runtime state behind `#[serde(skip)]` is fine: it is
/// derived in `setup`, after the build). As with typetag, the registering
/// crate must be linked (`use my_plugins as _;`).
#[macro_export]
macro_rules! monte_carlo_kernel {
    ($proposal:ty, $acceptance:ty) => {
        $crate::inventory::submit! {
            $crate::MonteCarloKernel::of::<$proposal, $acceptance>()
        }
    };
}

crate::monte_carlo_kernel!(GaussianTetris, HardCore);
crate::monte_carlo_kernel!(UniformDisc, HardCore);
