//! The plugin catalogue behind `discflow plugins`.
//!
//! A plugin does not need to be listed here to work (typetag finds it);
//! listing it makes it discoverable from the command line with an example
//! that the test suite checks parses.
//!
//! ```
//! discflow_core::inventory::submit! {
//!     discflow_core::PluginInfo {
//!         kind: discflow_core::PluginKind::Proposal,
//!         name: "MyMove",
//!         summary: "steps uniform in a square",
//!         example: "type = \"MyMove\"\ndelta = 0.05",
//!     }
//! }
//! ```

/// Which trait a plugin implements (which scenario table it goes in).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum PluginKind {
    /// `[model]`.
    Model,
    /// `[model] proposal = {...}` (Monte Carlo).
    Proposal,
    /// `[model] acceptance = {...}` (Monte Carlo).
    Acceptance,
    /// `[model] contact = {...}` (molecular dynamics).
    Contact,
    /// `[model] friction = {...}` (molecular dynamics).
    Friction,
    /// `[model] proposal = {...}` (a lattice model).
    HopProposal,
    /// `[model] acceptance = {...}` (a lattice model).
    HopRule,
    /// `[[boundaries]]`.
    Boundary,
    /// `[exit]`.
    Exit,
    /// `[reinjection]`.
    Reinjection,
    /// `[placement]`.
    Placement,
    /// `[[observers]]`.
    Observer,
    /// `[unclog] perturbation = {...}`.
    Perturbation,
    /// `[[analyses]]` (a study's).
    Analysis,
}

impl PluginKind {
    /// Every kind, in the order a scenario file uses them.
    pub const ALL: [PluginKind; 14] = [
        PluginKind::Placement,
        PluginKind::Boundary,
        PluginKind::Model,
        PluginKind::Proposal,
        PluginKind::Acceptance,
        PluginKind::Contact,
        PluginKind::Friction,
        PluginKind::HopProposal,
        PluginKind::HopRule,
        PluginKind::Exit,
        PluginKind::Reinjection,
        PluginKind::Observer,
        PluginKind::Perturbation,
        PluginKind::Analysis,
    ];

    /// Where this kind goes in a scenario file.
    pub fn table(&self) -> &'static str {
        match self {
            PluginKind::Model => "[model]",
            PluginKind::Proposal => "[model] proposal",
            PluginKind::Acceptance => "[model] acceptance",
            PluginKind::Contact => "[model] contact",
            PluginKind::Friction => "[model] friction",
            PluginKind::HopProposal => "[model] proposal (lattice models)",
            PluginKind::HopRule => "[model] acceptance (lattice models)",
            PluginKind::Boundary => "[[boundaries]]",
            PluginKind::Exit => "[exit]",
            PluginKind::Reinjection => "[reinjection]",
            PluginKind::Placement => "[placement]",
            PluginKind::Observer => "[[observers]]",
            PluginKind::Perturbation => "[unclog] perturbation",
            PluginKind::Analysis => "[[analyses]]",
        }
    }
}

/// One catalogue entry.
#[derive(Debug)]
pub struct PluginInfo {
    /// The trait it implements.
    pub kind: PluginKind,
    /// Its `type = "..."` name.
    pub name: &'static str,
    /// One line on what it does.
    pub summary: &'static str,
    /// A TOML table body that configures it, every field shown with its
    /// default (comments say which are optional).
    pub example: &'static str,
}

inventory::collect!(PluginInfo);

/// Every registered plugin, sorted by kind and name.
pub fn plugins() -> Vec<&'static PluginInfo> {
    let mut all: Vec<&PluginInfo> = inventory::iter::<PluginInfo>.into_iter().collect();
    all.sort_by_key(|p| (p.kind, p.name));
    all
}

/// The value of a plugin trait object as its concrete type `T`, rebuilt
/// from its configuration: serialised (typetag writes `{"type": "Name",
/// ...fields}`) and read back as a `T`. Kernel registries use it to run a
/// registered plugin in a loop monomorphised for `T` without any downcast;
/// it happens once per replica. `None` when the configuration does not read
/// as a `T`; the caller also compares the type names, since two types with
/// the same fields would both read.
///
/// ```
/// use discflow_core::{MoveProposal, SimRng, World, registry};
/// use serde::{Deserialize, Serialize};
///
/// #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
/// struct Still { scale: f64 }
/// #[typetag::serde]
/// impl MoveProposal for Still {
///     fn propose(&mut self, _: usize, _: &World, _: &mut SimRng) -> discflow_core::DVec2 {
///         discflow_core::DVec2::ZERO
///     }
/// }
///
/// let boxed: Box<dyn MoveProposal> = Box::new(Still { scale: 0.5 });
/// assert_eq!(registry::rebuild::<Still>(&*boxed), Some(Still { scale: 0.5 }));
/// ```
pub fn rebuild<T: serde::de::DeserializeOwned>(
    plugin: &(impl serde::Serialize + ?Sized),
) -> Option<T> {
    let mut value = serde_json::to_value(plugin).ok()?;
    if let Some(fields) = value.as_object_mut() {
        fields.remove("type");
    }
    serde_json::from_value(value).ok()
}
