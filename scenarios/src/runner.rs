//! The ensemble runner: every replica of a scenario, in parallel, with
//! progress, each result written as soon as it is known.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;

use crate::load::LoadedScenario;
use crate::replica;
use crate::results::{self, PointSummary, ReplicaResult, Summary};

/// How to show progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar with ETA on stderr when it is a terminal, else a line per
    /// finished replica.
    Auto,
    /// Nothing.
    Quiet,
}

/// Options of a run that do not change its results.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Worker threads; `None`: all cores.
    pub threads: Option<usize>,
    /// Progress display.
    pub progress: ProgressMode,
}

/// Why a run failed.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The output folder cannot be written.
    #[error("{path}: {message}")]
    Output {
        /// The path.
        path: String,
        /// What failed.
        message: String,
    },
    /// A replica failed because of the scenario (placement did not fit, ...).
    #[error("{0}")]
    Scenario(crate::ScenarioError),
    /// A replica failed while running.
    #[error("replica {replica} (seed {seed}): {message}")]
    Replica {
        /// Replica index.
        replica: u32,
        /// Its seed.
        seed: u64,
        /// What went wrong.
        message: String,
    },
    /// The thread pool could not start.
    #[error("cannot start {threads} worker threads: {message}")]
    Threads {
        /// Requested threads.
        threads: usize,
        /// Why.
        message: String,
    },
}

fn output_error(path: &Path, e: impl std::fmt::Display) -> RunError {
    RunError::Output {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Checks up front that the output folder can be written.
pub fn prepare_output(out: &Path) -> Result<(), RunError> {
    std::fs::create_dir_all(out.join("replicas"))
        .map_err(|e| output_error(out, format!("cannot create the output folder: {e}")))?;
    let probe = out.join(".write-test");
    results::write_atomic(&probe, "ok\n")
        .map_err(|e| output_error(out, format!("cannot write into the output folder: {e}")))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Runs every replica of `loaded` and writes the replica files, the resolved
/// scenario and `summary.json` into `opts.out`.
pub fn run(loaded: &LoadedScenario, opts: &RunOptions) -> Result<Summary, RunError> {
    prepare_output(&opts.out)?;
    let scenario_file = opts.out.join("scenario.toml");
    results::write_atomic(&scenario_file, &loaded.resolved_toml())
        .map_err(|e| output_error(&scenario_file, e))?;

    let replicas = loaded.scenario.run.replicas;
    let per_replica = loaded.plan.warmup + loaded.plan.measure;
    let show = opts.progress == ProgressMode::Auto;
    let bar = (show && std::io::stderr().is_terminal()).then(|| {
        let bar = ProgressBar::new(per_replica * replicas as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {elapsed_precise} [{wide_bar}] {percent:>3}% {msg}, ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_message(format!("0/{replicas} replicas"));
        bar
    });
    let lines = show && bar.is_none();
    let done = AtomicU32::new(0);
    let stop = AtomicBool::new(false);
    let first_error: Mutex<Option<RunError>> = Mutex::new(None);
    let started = Instant::now();

    let work = |r: u32| -> Option<ReplicaResult> {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        let mut progress = |n: u64| {
            if let Some(b) = &bar {
                b.inc(n);
            }
        };
        let outcome = replica::run(loaded, 0, r, &mut progress, Some(&stop));
        let result = outcome
            .map_err(|e| replica_error(loaded, r, e))
            .and_then(|res| {
                let path = results::replica_path(&opts.out, 0, r);
                results::write_atomic(&path, &results::to_json(&res))
                    .map_err(|e| output_error(&path, e))?;
                Ok(res)
            });
        match result {
            Ok(res) => {
                let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(b) = &bar {
                    b.set_message(format!("{n}/{replicas} replicas"));
                }
                if lines {
                    eprintln!(
                        "replica {n}/{replicas} done: flow rate {:.6} per {}{} ({:.1} s)",
                        res.flow_rate,
                        loaded.scenario.model.time_unit(),
                        if res.clogged { ", clogged" } else { "" },
                        started.elapsed().as_secs_f64()
                    );
                }
                Some(res)
            }
            Err(e) => {
                if !matches!(e, RunError::Replica { ref message, .. } if message == "interrupted") {
                    let mut slot = first_error.lock().unwrap_or_else(|p| p.into_inner());
                    slot.get_or_insert(e);
                }
                stop.store(true, Ordering::Relaxed);
                None
            }
        }
    };

    let mut pool = rayon::ThreadPoolBuilder::new();
    if let Some(t) = opts.threads {
        pool = pool.num_threads(t);
    }
    let pool = pool.build().map_err(|e| RunError::Threads {
        threads: opts.threads.unwrap_or(0),
        message: e.to_string(),
    })?;
    let finished: Vec<Option<ReplicaResult>> =
        pool.install(|| (0..replicas).into_par_iter().map(work).collect());
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    let finished: Vec<ReplicaResult> = finished.into_iter().flatten().collect();

    let summary = Summary {
        scenario: loaded.scenario.name.clone(),
        time_unit: loaded.scenario.model.time_unit().to_string(),
        points: vec![PointSummary::from_replicas(
            loaded.params.clone(),
            &finished,
        )],
    };
    let path = opts.out.join("summary.json");
    results::write_atomic(&path, &results::to_json(&summary))
        .map_err(|e| output_error(&path, e))?;
    Ok(summary)
}

fn replica_error(loaded: &LoadedScenario, replica: u32, e: discflow_core::Error) -> RunError {
    let seed = discflow_core::rng::run_seed(loaded.scenario.seed, 0, replica as u64);
    match e {
        discflow_core::Error::Field(f) => RunError::Scenario(loaded.source.error(
            &f.field,
            format!("{} (replica {replica}, seed {seed})", f.message),
            &loaded.overrides,
        )),
        other => RunError::Replica {
            replica,
            seed,
            message: other.to_string(),
        },
    }
}
