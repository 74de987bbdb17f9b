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
    all.extend(files("scenarios/examples"));
    all.extend(files("scenarios/studies"));
    for path in all {
        let (result, _) = outcome(&path);
        if let Err(e) = result {
            panic!("{}: {e}", path.display());
        }
    }
}

/// The command-line half of the harness: every file under `tests/bad/cli/`
/// is a command line, one argument per line after its comment lines, with
/// the exit code and the exact first line of stderr it must give:
///
/// ```text
/// # expect: error: invalid value '0' for '--threads <N>': 0 is not in 1..4294967295
/// # code: 2
/// run
/// {small}
/// --threads
/// 0
/// ```
///
/// `{small}` is the small snapshot scenario, `{tmp}` an empty folder (the
/// working directory).
#[test]
fn every_bad_command_line_fails_with_its_stated_message() {
    let bless = std::env::var_os("DISCFLOW_BLESS").is_some();
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad/cli");
    let mut all: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/bad/cli exists")
        .map(|e| e.expect("dir entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "args"))
        .collect();
    all.sort();
    assert!(
        all.len() >= 20,
        "the harness holds {} command lines",
        all.len()
    );
    let small = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios/snapshot/small-hopper.toml")
        .display()
        .to_string();
    let mut failures = Vec::new();
    for path in all {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let text = std::fs::read_to_string(&path).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let fill = |s: &str| {
            s.replace("{small}", &small)
                .replace("{tmp}", &tmp.path().display().to_string())
        };
        let (mut expect, mut code, mut args) = (None, None, Vec::new());
        for line in text.lines() {
            if let Some(e) = line.strip_prefix("# expect: ") {
                expect = Some(fill(e));
            } else if let Some(c) = line.strip_prefix("# code: ") {
                code = c.trim().parse::<i32>().ok();
            } else if !line.starts_with('#') {
                args.push(fill(line));
            }
        }
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_discflow"))
            .args(&args)
            .current_dir(tmp.path())
            .output()
            .expect("the binary runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let first = stderr.lines().next().unwrap_or("").to_string();
        let got_code = out.status.code();
        if bless {
            println!("{name}\n  # expect: {first}\n  # code: {got_code:?}");
            continue;
        }
        if out.status.success() {
            failures.push(format!("{name}: succeeded"));
        } else if got_code != code {
            failures.push(format!("{name}: exit code {got_code:?}, want {code:?}"));
        } else if Some(&first) != expect.as_ref() {
            failures.push(format!(
                "{name}:\n  want: {}\n  got:  {first}",
                expect.unwrap_or_default()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
