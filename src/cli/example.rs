//! `discflow example`: print an embedded scenario.

use discflow_scenarios::embedded;

use super::Failure;

pub(super) fn example(name: Option<&str>) -> Result<(), Failure> {
    match name {
        None => {
            println!("embedded scenarios (print one with `discflow example NAME`):");
            for n in embedded::names() {
                println!("  {n}");
            }
            Ok(())
        }
        Some(n) => match embedded::get(n) {
            Some(text) => {
                print!("{text}");
                Ok(())
            }
            None => Err(Failure::input(format!(
                "no embedded scenario `{n}`; known: {}",
                embedded::names().join(", ")
            ))),
        },
    }
}
