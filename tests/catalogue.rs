//! Every plugin in the `discflow plugins` catalogue: its example parses into
//! the trait it claims, under the name it claims.

use discflow::core::registry::{PluginKind, plugins};
use discflow::core::{
    AcceptanceRule, Analysis, Boundary, ContactLaw, Exit, Model, MoveProposal, Observer, Placement,
    Reinjection,
};
use hopper_extras as _;
use uniform_square as _;

fn name_of(kind: PluginKind, example: &str) -> Result<&'static str, toml::de::Error> {
    Ok(match kind {
        PluginKind::Model => toml::from_str::<Box<dyn Model>>(example)?.typetag_name(),
        PluginKind::Proposal => toml::from_str::<Box<dyn MoveProposal>>(example)?.typetag_name(),
        PluginKind::Contact => toml::from_str::<Box<dyn ContactLaw>>(example)?.typetag_name(),
        PluginKind::Friction => {
            toml::from_str::<Box<dyn discflow::core::FrictionLaw>>(example)?.typetag_name()
        }
        PluginKind::Acceptance => {
            toml::from_str::<Box<dyn AcceptanceRule>>(example)?.typetag_name()
        }
        PluginKind::Boundary => toml::from_str::<Box<dyn Boundary>>(example)?.typetag_name(),
        PluginKind::Exit => toml::from_str::<Box<dyn Exit>>(example)?.typetag_name(),
        PluginKind::Reinjection => toml::from_str::<Box<dyn Reinjection>>(example)?.typetag_name(),
        PluginKind::Placement => toml::from_str::<Box<dyn Placement>>(example)?.typetag_name(),
        PluginKind::Observer => toml::from_str::<Box<dyn Observer>>(example)?.typetag_name(),
        PluginKind::Analysis => toml::from_str::<Box<dyn Analysis>>(example)?.typetag_name(),
        PluginKind::Perturbation => {
            toml::from_str::<Box<dyn discflow::core::Perturbation>>(example)?.typetag_name()
        }
        PluginKind::HopProposal => {
            toml::from_str::<Box<dyn discflow::core::HopProposal>>(example)?.typetag_name()
        }
        PluginKind::HopRule => {
            toml::from_str::<Box<dyn discflow::core::HopRule>>(example)?.typetag_name()
        }
    })
}

#[test]
fn every_catalogue_example_parses() {
    let all = plugins();
    assert!(all.len() >= 10);
    for p in all {
        match name_of(p.kind, p.example) {
            Ok(name) => assert_eq!(name, p.name, "{} example names another type", p.name),
            Err(e) => panic!("{} example does not parse: {e}\n{}", p.name, p.example),
        }
    }
}
