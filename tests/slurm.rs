//! `discflow slurm` against a real SLURM cluster (slurmctld + slurmd +
//! munged on this machine, started by `.ci/slurm-up.sh`, which `.ci/run`
//! calls). Without a reachable cluster the cluster test prints why it is
//! skipped; with `DISCFLOW_REQUIRE_SLURM=1` (set by `.ci/run` once the
//! cluster is up) it fails instead, so CI never skips it silently.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn sweep() -> String {
    root()
        .join("scenarios/snapshot/small-sweep.toml")
        .display()
        .to_string()
}

fn discflow(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_discflow"))
        .args(args)
        .env_remove("RUST_BACKTRACE")
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Why no cluster can be used here, or `None` when one answers.
fn no_cluster() -> Option<String> {
    match Command::new("sinfo").args(["-h", "-o", "%t"]).output() {
        Err(e) => Some(format!("sinfo cannot run ({e}): SLURM is not installed")),
        Ok(o) if !o.status.success() => Some(format!(
            "sinfo failed: {}",
            String::from_utf8_lossy(&o.stderr).trim()
        )),
        Ok(o) => {
            let states = String::from_utf8_lossy(&o.stdout);
            if states
                .lines()
                .any(|s| s.starts_with("idle") || s.starts_with("mix") || s.starts_with("alloc"))
            {
                None
            } else {
                Some(format!("no node is up (sinfo: {})", states.trim()))
            }
        }
    }
}

/// Returns whether to go on; prints the reason for skipping.
fn cluster_or_skip(test: &str) -> bool {
    let Some(why) = no_cluster() else {
        return true;
    };
    if std::env::var_os("DISCFLOW_REQUIRE_SLURM").is_some() {
        panic!("{test}: DISCFLOW_REQUIRE_SLURM is set but {why}");
    }
    eprintln!(
        "SKIPPED {test}: {why}. Start a single-node cluster with `eval \"$(.ci/slurm-up.sh)\"` (root; installs slurm-wlm and munge)"
    );
    false
}

fn job_state(id: &str) -> String {
    Command::new("scontrol")
        .args(["show", "job", id])
        .output()
        .map(|o| {
            String::from_utf8_lossy(&o.stdout)
                .split_whitespace()
                .find_map(|w| w.strip_prefix("JobState=").map(str::to_string))
                .unwrap_or_default()
        })
        .unwrap_or_default()
}

#[test]
fn a_sweep_submitted_to_slurm_merges_to_the_bytes_of_one_machine() {
    if !cluster_or_skip("a_sweep_submitted_to_slurm_merges_to_the_bytes_of_one_machine") {
        return;
    }
    // job scripts run on the cluster's node: a folder it can write
    let dir = tempfile::tempdir().unwrap();
    let sweep = sweep();
    same_bytes_on_slurm_and_one_machine(dir.path(), &sweep, "run.measure=2500");

    // a submission SLURM rejects: its own message
    let o = discflow(&[
        "slurm",
        &sweep,
        "--tasks",
        "2",
        "--partition",
        "no-such-partition",
        "--out",
        &dir.path().join("rejected").display().to_string(),
    ]);
    assert_eq!(o.status.code(), Some(1));
    let msg = stderr(&o);
    assert!(
        msg.starts_with("error: sbatch rejected the array job: sbatch: error: "),
        "{msg}"
    );
    assert!(msg.to_lowercase().contains("partition"), "{msg}");
}

/// A lattice model's sweep (the lattice Tetris model at two heights of its
/// obstacle and two sideways weights, normalised by the obstacle-free
/// reference) through SLURM: the bytes of one machine.
#[test]
fn a_lattice_sweep_submitted_to_slurm_merges_to_the_bytes_of_one_machine() {
    if !cluster_or_skip("a_lattice_sweep_submitted_to_slurm_merges_to_the_bytes_of_one_machine") {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(root().join("scenarios/snapshot/small-lattice-tetris.toml"))
        .unwrap();
    let sweep = dir.path().join("lattice-sweep.toml");
    std::fs::write(
        &sweep,
        format!(
            "{base}\n[sweep]\n\"boundaries.1.height\" = [5.0, 8.0]\n\"model.side\" = [0.5, 2.0]\n\n[normalize]\nremove = [\"boundaries.1\"]\n"
        ),
    )
    .unwrap();
    same_bytes_on_slurm_and_one_machine(
        dir.path(),
        &sweep.display().to_string(),
        "run.measure=1500",
    );
}

/// Submits `sweep` (with `--set set`) as a 4-task array and its merge, waits
/// for the merge, runs the same study on this machine without shards, and
/// compares every file of the two folders.
fn same_bytes_on_slurm_and_one_machine(dir: &Path, sweep: &str, set: &str) {
    let out = dir.join("cluster");
    let o = discflow(&[
        "slurm",
        sweep,
        "--set",
        set,
        "--tasks",
        "4",
        "--out",
        &out.display().to_string(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(stdout.contains("submitted array job "), "{stdout}");
    let merge_id = stdout
        .split("merge job ")
        .nth(1)
        .and_then(|r| r.split_whitespace().next())
        .unwrap_or_else(|| panic!("no merge job id in: {stdout}"))
        .to_string();

    let start = Instant::now();
    let summary = out.join("summary.json");
    loop {
        let state = job_state(&merge_id);
        if state == "COMPLETED" && summary.exists() {
            break;
        }
        let logs = || {
            std::fs::read_dir(out.join("slurm/logs"))
                .map(|d| {
                    d.filter_map(|e| e.ok())
                        .map(|e| {
                            format!(
                                "--- {}\n{}",
                                e.path().display(),
                                std::fs::read_to_string(e.path()).unwrap_or_default()
                            )
                        })
                        .collect::<Vec<_>>()
                        .join("\n")
                })
                .unwrap_or_default()
        };
        assert!(
            !matches!(
                state.as_str(),
                "FAILED" | "CANCELLED" | "TIMEOUT" | "NODE_FAIL" | "OUT_OF_MEMORY"
            ) && !state.starts_with("DependencyNeverSatisfied"),
            "merge job {merge_id} is {state}\n{}",
            logs()
        );
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "merge job {merge_id} not done after 5 minutes (state {state})\n{}",
            logs()
        );
        std::thread::sleep(Duration::from_millis(250));
    }

    // the same study on one machine, no shards
    let single = dir.join("single");
    let o = discflow(&[
        "run",
        sweep,
        "--set",
        set,
        "--out",
        &single.display().to_string(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut compared = 0;
    for entry in std::fs::read_dir(&single).unwrap() {
        let p: PathBuf = entry.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().into_owned();
        if p.is_file() && !name.starts_with('.') {
            let (a, b) = (
                std::fs::read(&p).unwrap(),
                std::fs::read(out.join(&name)).unwrap_or_default(),
            );
            if name == "run.json" {
                // the same record; the single run's provenance says when and
                // where it ran, a merge has none
                let mut a: serde_json::Value = serde_json::from_slice(&a).unwrap();
                let b: serde_json::Value = serde_json::from_slice(&b).unwrap();
                assert!(a.as_object_mut().unwrap().remove("provenance").is_some());
                assert_eq!(
                    a, b,
                    "run.json differs between the SLURM run and one machine"
                );
            } else {
                assert_eq!(a, b, "{name} differs between the SLURM run and one machine");
            }
            compared += 1;
        }
    }
    assert!(compared >= 6, "{compared} files compared");
    for entry in std::fs::read_dir(single.join("replicas")).unwrap() {
        let p = entry.unwrap().path();
        let q = out.join("replicas").join(p.file_name().unwrap());
        assert_eq!(
            common::outside_provenance(&std::fs::read(&p).unwrap()),
            common::outside_provenance(&std::fs::read(&q).unwrap()),
            "{} differs between the SLURM run and one machine",
            p.display()
        );
    }
}

#[test]
fn slurm_command_line_mistakes_are_clear_errors() {
    let sweep = sweep();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("o").display().to_string();
    let o = discflow(&["slurm", &sweep, "--tasks", "0", "--dry-run"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "error: --tasks 0: expected at least 1 array task\n"
    );
    let o = discflow(&["slurm", &sweep, "--time", "4h", "--dry-run"]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(
        stderr(&o),
        "error: --time 4h: expected [D-]HH:MM:SS, for example 04:00:00 or 1-12:00:00\n"
    );
    // more tasks than (point, replica) pairs: clamped, and said so
    let o = discflow(&[
        "slurm",
        &sweep,
        "--tasks",
        "500",
        "--dry-run",
        "--out",
        &out,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        stderr(&o),
        "note: --tasks 500 is more than the study's 28 (point, replica) pairs: using 28 array tasks\n"
    );
    let script = String::from_utf8_lossy(&o.stdout);
    assert!(script.contains("#SBATCH --array=0-27\n"), "{script}");
    assert!(
        script.contains("--shard \"$SLURM_ARRAY_TASK_ID/28\""),
        "{script}"
    );
    assert!(
        script.contains("sbatch --parsable --dependency=afterok:"),
        "{script}"
    );
    // no sbatch on PATH
    let empty = tempfile::tempdir().unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_discflow"))
        .args(["slurm", &sweep, "--tasks", "2", "--out", &out])
        .env("PATH", empty.path())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "error: sbatch not found on PATH: run this on a SLURM login node (or use --dry-run to see the scripts)\n"
    );
}
