//! The bad-input harness: every file under `tests/bad/` is a scenario with a
//! mistake, and states the exact error it must produce:
//!
//! ```toml
//! # expect: angle-closes-hopper.toml:11:1: boundaries.0.angle: 0.5 closes the hopper ...
//! # set: run.measure=10        (optional: command-line overrides to apply)
//! ```
//!
//! The scenario is loaded as a study (every sweep point, reference and
//! companion) and, if that succeeds, the initial state of each run set's
//! first replica is built (placement errors appear only then). Every file under
//! `tests/good/` must load and place without error.
//!
//! Set `DISCFLOW_BLESS=1` to print the messages instead of checking them.

use std::path::Path;

use discflow::scenarios::study::Task;
use discflow::scenarios::{Override, Study, replica};

fn outcome(path: &Path) -> (Result<(), String>, Option<String>) {
    let text = std::fs::read_to_string(path).expect("readable test file");
    let mut expect = None;
    let mut overrides = Vec::new();
    for line in text.lines() {
        if let Some(e) = line.strip_prefix("# expect: ") {
            expect = Some(e.to_string());
        } else if let Some(s) = line.strip_prefix("# set: ") {
            overrides.push(Override::parse(s).expect("valid --set in test file"));
        }
    }
    let file = path.file_name().unwrap().to_string_lossy().into_owned();
    let result = Study::load_text(&file, &text, &overrides)
        .map_err(|e| e.to_string())
        .and_then(|study| {
            // the first replica of every run set must place
            for (k, set) in study.runs.iter().enumerate() {
                let seed = study.seed(Task { run: k, replica: 0 });
                replica::initial_world(&set.loaded, seed).map_err(|e| {
                    set.loaded
                        .source
                        .error(&e.field, e.message, &set.loaded.overrides)
                        .to_string()
                })?;
            }
            Ok(())
        });
    (result, expect)
}

fn files(dir: &str) -> Vec<std::path::PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("test folder exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml") && !p.ends_with("Cargo.toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_bad_file_fails_with_its_stated_message() {
    let bless = std::env::var_os("DISCFLOW_BLESS").is_some();
    let mut failures = Vec::new();
    let all = files("tests/bad");
    assert!(all.len() >= 30, "the harness holds {} files", all.len());
    for path in all {
        let (result, expect) = outcome(&path);
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        match (result, expect) {
            (Ok(()), _) => failures.push(format!("{name}: loaded without error")),
            (Err(got), _) if bless => println!("{name}\n  # expect: {got:?}"),
            (Err(_), None) => failures.push(format!("{name}: no `# expect:` line")),
            (Err(got), Some(want)) if got != want => {
                failures.push(format!("{name}:\n  want: {want}\n  got:  {got}"))
            }
            _ => {}
        }
    }
    assert!(failures.is_empty(), "\n{}", failures.join("\n"));
}

#[test]
fn every_good_file_loads_and_places() {
    let mut all = files("tests/good");
    all.extend(files("scenarios"));
    all.extend(files("scenarios/snapshot"));
    all.extend(files("scenarios/bench"));
    all.extend(files("scenarios/paper"));
    for path in all {
        let (result, _) = outcome(&path);
        if let Err(e) = result {
            panic!("{}: {e}", path.display());
        }
    }
}
