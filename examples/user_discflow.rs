//! The `discflow` command with a user's own plugin crates linked in: the
//! whole program is these lines. Linking matters — the registrations of a
//! crate that no code names are dropped by the linker, so name each one.
//!
//! ```sh
//! cargo run --release --example user_discflow -- plugins
//! cargo run --release --example user_discflow -- run my-scenario.toml
//! ```

use hopper_extras as _;
use uniform_square as _;

fn main() -> std::process::ExitCode {
    discflow::cli::main()
}
