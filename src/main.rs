//! The `discflow` command. Everything is in [`discflow::cli`], so a binary
//! that links extra plugin crates is three lines (see the README).

fn main() -> std::process::ExitCode {
    discflow::cli::main()
}
