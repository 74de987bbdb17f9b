//! The ensemble runner: every task of a study (or of one shard of it), in
//! parallel, with progress, each result written as soon as it is known.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::replica;
use crate::results::{self, ReplicaResult, Results, Summary};
use crate::study::{Study, Task};

/// How to show progress.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ProgressMode {
    /// A bar with ETA on stderr when it is a terminal, else a line per
    /// finished replica.
    Auto,
    /// Nothing.
    Quiet,
}

/// Shard `index` of `count` (0-based): the tasks whose position in the
/// canonical task list is `index` modulo `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard, `0 <= index < count`.
    pub index: u32,
    /// How many shards.
    pub count: u32,
}

impl Shard {
    /// Parses `I/N`.
    pub fn parse(s: &str) -> Result<Self, String> {
        let bad = || format!("--shard {s}: expected I/N with 0 <= I < N, for example 0/4");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: u32 = i.trim().parse().map_err(|_| bad())?;
        let count: u32 = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// Whether task number `k` of the canonical list is in this shard.
    pub fn owns(&self, k: usize) -> bool {
        k % self.count as usize == self.index as usize
    }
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
    /// Run only this shard (then no summary is written: merge the shards).
    pub shard: Option<Shard>,
}

/// `run.json`: how an output folder was made, enough to rebuild its study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// discflow version.
    pub discflow: String,
    /// Scenario name.
    pub scenario: String,
    /// The scenario file as given.
    pub file: String,
    /// The overrides, as `PATH=VALUE`.
    pub overrides: Vec<String>,
    /// The shard, if this folder holds one.
    pub shard: Option<Shard>,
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
    #[error("{run} replica {replica} (seed {seed}): {message}")]
    Replica {
        /// Run set.
        run: String,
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
    /// Shard outputs that cannot be merged.
    #[error("{0}")]
    Merge(String),
}

pub(crate) fn output_error(path: &Path, e: impl std::fmt::Display) -> RunError {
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
    results::write_atomic(&probe, b"ok\n")
        .map_err(|e| output_error(out, format!("cannot write into the output folder: {e}")))?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// The record of a study run with `shard`.
pub fn record(study: &Study, shard: Option<Shard>) -> RunRecord {
    RunRecord {
        discflow: env!("CARGO_PKG_VERSION").to_string(),
        scenario: study.name.clone(),
        file: study.source.file.clone(),
        overrides: study.overrides.iter().map(|o| o.to_arg()).collect(),
        shard,
    }
}

/// The study document as written to `scenario.toml`.
pub fn document_toml(study: &Study) -> String {
    toml::to_string(&study.document).unwrap_or_else(|_| study.source.text.clone())
}

/// Runs the study's tasks (those of `opts.shard`) and writes the replica
/// files, `scenario.toml`, `run.json` and — for a whole study — the
/// summary, CSV and figures into `opts.out`. Returns the summary for a whole
/// study, `None` for a shard.
pub fn run(study: &Study, opts: &RunOptions) -> Result<Option<Summary>, RunError> {
    prepare_output(&opts.out)?;
    let write = |name: &str, text: &str| {
        let path = opts.out.join(name);
        results::write_atomic(&path, text.as_bytes()).map_err(|e| output_error(&path, e))
    };
    write("scenario.toml", &document_toml(study))?;
    write("run.json", &results::to_json(&record(study, opts.shard)))?;

    let all = study.tasks();
    let tasks: Vec<Task> = all
        .iter()
        .enumerate()
        .filter(|(k, _)| opts.shard.is_none_or(|s| s.owns(*k)))
        .map(|(_, t)| *t)
        .collect();
    let results = execute(study, &tasks, opts)?;
    if opts.shard.is_some() {
        return Ok(None);
    }
    let summary = results::summarise(study, &results);
    crate::outputs::write(study, &summary, &results, &opts.out)?;
    Ok(Some(summary))
}

fn execute(study: &Study, tasks: &[Task], opts: &RunOptions) -> Result<Results, RunError> {
    let total_steps: u64 = tasks
        .iter()
        .map(|t| {
            let plan = &study.runs[t.run].loaded.plan;
            plan.warmup + plan.measure
        })
        .sum();
    let n = tasks.len();
    let show = opts.progress == ProgressMode::Auto;
    let bar = (show && std::io::stderr().is_terminal()).then(|| {
        let bar = ProgressBar::new(total_steps);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} {elapsed_precise} [{wide_bar}] {percent:>3}% {msg}, ETA {eta}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_message(format!("0/{n} replicas"));
        bar
    });
    let lines = show && bar.is_none();
    let done = AtomicU32::new(0);
    let stop = AtomicBool::new(false);
    let first_error: Mutex<Option<RunError>> = Mutex::new(None);
    let started = Instant::now();

    let work = |task: &Task| -> Option<(Task, ReplicaResult)> {
        if stop.load(Ordering::Relaxed) {
            return None;
        }
        let set = &study.runs[task.run];
        let seed = study.seed(*task);
        let mut progress = |k: u64| {
            if let Some(b) = &bar {
                b.inc(k);
            }
        };
        let outcome = replica::run(
            &set.loaded,
            &set.stem,
            task.replica,
            seed,
            &mut progress,
            Some(&stop),
        );
        let result = outcome
            .map_err(|e| replica_error(study, *task, seed, e))
            .and_then(|res| {
                let path = results::replica_path(&opts.out, &set.stem, task.replica);
                results::write_atomic(&path, results::to_json(&res).as_bytes())
                    .map_err(|e| output_error(&path, e))?;
                Ok(res)
            });
        match result {
            Ok(res) => {
                let k = done.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(b) = &bar {
                    b.set_message(format!("{k}/{n} replicas"));
                }
                if lines {
                    eprintln!(
                        "[{k}/{n}] {}-r{:04}: flow rate {:.6} per {}{} ({:.1} s)",
                        set.stem,
                        task.replica,
                        res.flow_rate,
                        set.loaded.scenario.model.time_unit(),
                        if res.clogged { ", clogged" } else { "" },
                        started.elapsed().as_secs_f64()
                    );
                }
                Some((*task, res))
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
    let finished: Vec<Option<(Task, ReplicaResult)>> =
        pool.install(|| tasks.par_iter().map(work).collect());
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    if let Some(e) = first_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(e);
    }
    Ok(finished.into_iter().flatten().collect())
}

fn replica_error(study: &Study, task: Task, seed: u64, e: discflow_core::Error) -> RunError {
    let set = &study.runs[task.run];
    match e {
        discflow_core::Error::Field(f) => RunError::Scenario(set.loaded.source.error(
            &f.field,
            format!(
                "{} ({} replica {}, seed {seed})",
                f.message, set.stem, task.replica
            ),
            &set.loaded.overrides,
        )),
        other => RunError::Replica {
            run: set.stem.clone(),
            replica: task.replica,
            seed,
            message: other.to_string(),
        },
    }
}
