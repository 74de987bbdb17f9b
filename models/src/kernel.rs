//! What the two kernel registries share (Monte Carlo cycles registered per
//! (proposal, acceptance) pair, MD integrators per contact law): a
//! registered kernel builds its compiled dynamics when a model's plugins
//! are of its types, rebuilt from their configuration.

use discflow_core::{Dynamics, Recycler, inventory, registry};
use serde::Serialize;
use serde::de::DeserializeOwned;

/// One entry of a kernel registry.
pub(crate) trait Kernel: inventory::Collect {
    /// The model configuration it compiles for.
    type Model;
    /// Its compiled dynamics, if `model`'s plugins are of its types.
    fn build(&self, model: &Self::Model, recycler: &Recycler) -> Option<Box<dyn Dynamics>>;
}

/// The compiled dynamics of the first registered kernel that fits `model`.
pub(crate) fn compiled<K: Kernel>(
    model: &K::Model,
    recycler: &Recycler,
) -> Option<Box<dyn Dynamics>> {
    inventory::iter::<K>
        .into_iter()
        .find_map(|kernel| kernel.build(model, recycler))
}

/// A plugin's value as `T`, if the plugin is one: rebuilt from its
/// configuration ([`registry::rebuild`]) and of the same type name.
pub(crate) fn concrete<T: DeserializeOwned>(
    plugin: &(impl Serialize + ?Sized),
    name: &str,
    name_of: impl Fn(&T) -> &'static str,
) -> Option<T> {
    registry::rebuild(plugin).filter(|t: &T| name_of(t) == name)
}
