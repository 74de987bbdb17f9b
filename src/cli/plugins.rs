//! `discflow plugins`: the catalogue of plugins a scenario can name.

use discflow_core::registry::{self, PluginKind};
use discflow_core::{Observer, Trigger};

use super::Failure;

pub(super) fn plugins(name: Option<&str>) -> Result<(), Failure> {
    let all = registry::plugins();
    if let Some(name) = name {
        let Some(p) = all.iter().find(|p| p.name.eq_ignore_ascii_case(name)) else {
            let names: Vec<&str> = all.iter().map(|p| p.name).collect();
            return Err(Failure::input(format!(
                "no plugin `{name}`; known: {}",
                names.join(", ")
            )));
        };
        println!("{} — {}", p.name, p.summary);
        println!("goes in: {}\n", p.kind.table());
        println!("{}", p.example);
        if p.kind == PluginKind::Observer {
            println!("{}", every_line(p.example));
        }
        return Ok(());
    }
    for kind in PluginKind::ALL {
        println!("{}", kind.table());
        for p in all.iter().filter(|p| p.kind == kind) {
            println!("  {:<18} {}", p.name, p.summary);
        }
    }
    println!("\n`discflow plugins NAME` shows a plugin's fields with their defaults.");
    Ok(())
}

/// The `every` line every observer table may have, with this observer's
/// default (what its own example gives).
fn every_line(example: &str) -> String {
    let default = match toml::from_str::<Box<dyn Observer>>(example) {
        Ok(o) if o.default_trigger() == Trigger::NEVER => "never",
        Ok(_) => "after every step",
        Err(_) => "the observer's",
    };
    format!(
        "every = 1000   # optional, any observer: model time between observations (default: {default})"
    )
}
