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
    // whether the sources built differ from that commit: tracked Rust
    // files, manifests or the lock file changed and not committed (a
    // binary built before its commit would otherwise name the one before)
    // from the top of the work tree: a pathspec is relative to the
    // directory git runs in, and this crate's is only one of the workspace's
    let root = output(Command::new("git").args(["-C", &dir, "rev-parse", "--show-toplevel"]));
    let top = root.clone().unwrap_or_else(|| dir.clone());
    let sources = ["*.rs", "*.toml", "Cargo.lock"];
    let git_in = |args: &[&str]| {
        let mut cmd = Command::new("git");
        cmd.args(["-C", &top]).args(args).arg("--").args(sources);
        output(&mut cmd)
    };
    let modified = git_in(&["status", "--porcelain", "--untracked-files=no"]).is_some();
    println!("cargo:rustc-env=DISCFLOW_SOURCE_MODIFIED={modified}");
    // so an edit anywhere is seen: every tracked source, paths relative to
    // the workspace root
    if let (Some(root), Some(files)) = (root, git_in(&["ls-files", "--full-name"])) {
        for file in files.lines() {
            println!(
                "cargo:rerun-if-changed={}",
                Path::new(&root).join(file).display()
            );
        }
    }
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
