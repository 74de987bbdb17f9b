//! Records the git commit and the compiler this crate is built from, for
//! the provenance of result files (`src/provenance.rs`).

use std::path::Path;
use std::process::Command;

fn output(cmd: &mut Command) -> Option<String> {
    let out = cmd.output().ok()?;
    let text = String::from_utf8(out.stdout).ok()?;
    (out.status.success() && !text.trim().is_empty()).then(|| text.trim().to_string())
}

fn main() {
    let dir = std::env::var("CARGO_MANIFEST_DIR").unwrap_or_default();
    let commit = output(Command::new("git").args(["-C", &dir, "rev-parse", "HEAD"]))
        .unwrap_or_else(|| "unknown".into());
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let rustc = output(Command::new(rustc).arg("--version")).unwrap_or_else(|| "unknown".into());
    println!("cargo:rustc-env=DISCFLOW_GIT_COMMIT={commit}");
    println!("cargo:rustc-env=DISCFLOW_RUSTC={rustc}");
    // a new commit changes HEAD or the branch it points to
    if let Some(git) =
        output(Command::new("git").args(["-C", &dir, "rev-parse", "--absolute-git-dir"]))
    {
        let git = Path::new(&git);
        println!("cargo:rerun-if-changed={}", git.join("HEAD").display());
        println!(
            "cargo:rerun-if-changed={}",
            git.join("packed-refs").display()
        );
        if let Some(branch) =
            output(Command::new("git").args(["-C", &dir, "symbolic-ref", "-q", "HEAD"]))
        {
            println!("cargo:rerun-if-changed={}", git.join(branch).display());
        }
    }
    println!("cargo:rerun-if-changed=build.rs");
}
