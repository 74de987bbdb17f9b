//! The command-line interface.
//!
//! A program that links its own plugin crates gets the whole `discflow`
//! command with them:
//!
//! ```no_run
//! // use my_plugins as _;   // links the crate, registering its plugins
//! fn main() -> std::process::ExitCode {
//!     discflow::cli::main()
//! }
//! ```

mod bench;
mod check;
mod example;
mod merge;
mod plugins;
mod run;
mod slurm;
mod snapshot;

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand};
use discflow_scenarios::{LoadedScenario, Override, Study};

/// Discs flowing through hoppers: the Tetris-like model and soft-disc dynamics.
///
/// Without a command, runs the embedded quick-start scenario.
#[derive(Debug, Parser)]
#[command(name = "discflow", version = discflow_scenarios::provenance::VERSION, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scenario (default: the embedded quick start) and write results.
    Run(RunArgs),
    /// Validate a scenario without running it.
    Check(CheckArgs),
    /// Time the inner loops: trial moves or particle-steps per second, one thread and all.
    Bench(bench::BenchArgs),
    /// List the plugins a scenario can name, or show one with its fields.
    Plugins {
        /// A plugin's type name, e.g. GaussianTetris.
        name: Option<String>,
    },
    /// Print an embedded scenario, to start a new file from.
    Example {
        /// Which one (omit to list them).
        name: Option<String>,
    },
    /// Combine the output folders of a sharded run into one.
    Merge(merge::MergeArgs),
    /// Redraw the figures of a finished output folder.
    Plot {
        /// The output folder.
        dir: PathBuf,
    },
    /// Draw a hopper with its discs coloured by n_hit / n_no_hit (paper Fig. 1b).
    Snapshot(snapshot::SnapshotArgs),
    /// Submit a sweep to SLURM: a job array of shards and a merge job after it.
    Slurm(slurm::SlurmArgs),
}

/// Options shared by the commands that load a scenario.
#[derive(Debug, Args)]
struct ScenarioArgs {
    /// Override a field: PATH=VALUE, VALUE in TOML (repeatable), e.g.
    /// --set model.proposal.alpha=0.439 --set boundaries.1.height=12.5
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Replicas per point (same as --set run.replicas=N).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    replicas: Option<u32>,
}

#[derive(Debug, Args)]
struct RunArgs {
    /// Scenario file (TOML); default: the embedded quick start.
    scenario: Option<PathBuf>,
    #[command(flatten)]
    common: ScenarioArgs,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    threads: Option<u32>,
    /// Output folder (default: results/<name>/).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// No progress output.
    #[arg(long, short)]
    quiet: bool,
    /// Run only shard I of N (0 <= I < N) of the study's replicas, for
    /// batch array jobs; combine the shards with `discflow merge`.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Discard the output folder's finished replicas and checkpoints and
    /// start over (needed when the scenario changed). Without it, a rerun
    /// into the same folder resumes.
    #[arg(long)]
    fresh: bool,
    /// Every K steps, check independently that no discs overlap (hard-core
    /// models), N is conserved, and nothing is NaN or outside the domain.
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u64).range(1..))]
    check: Option<u64>,
}

#[derive(Debug, Args)]
struct CheckArgs {
    /// Scenario file (TOML).
    scenario: PathBuf,
    #[command(flatten)]
    common: ScenarioArgs,
}

/// Parses the process's arguments, runs the command, reports a failure on
/// stderr; exit code 0 on success, 2 for bad input, 1 when a run failed.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // Ctrl-C (and SIGTERM, as sent by a scheduler at a time limit or on
    // pre-emption): every running replica saves a checkpoint, then the run
    // reports how to resume; a second signal ends the process at once.
    let _ = ctrlc::set_handler(|| {
        static SEEN: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
        if SEEN.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::process::exit(130);
        }
        if !discflow_scenarios::runner::interrupt_all() {
            // nothing to save (bench, merge, plot, or before a run started)
            std::process::exit(130);
        }
        eprintln!("\ninterrupted: saving checkpoints (Ctrl-C again to quit at once)");
    });
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", e.message);
            ExitCode::from(e.code)
        }
    }
}

/// Runs a command line (`["discflow", "run", ...]`) in this process.
pub fn run_args<I, T>(args: I) -> Result<(), Failure>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = Cli::try_parse_from(args).map_err(|e| Failure::input(e.to_string().trim_end()))?;
    dispatch(cli)
}

/// A failure to report: message and exit code (2: bad input, 1: run failed).
#[derive(Debug)]
pub struct Failure {
    /// What to print after `error: `.
    pub message: String,
    /// The process exit code.
    pub code: u8,
}

impl Failure {
    fn input(message: impl std::fmt::Display) -> Self {
        Self {
            message: message.to_string(),
            code: 2,
        }
    }
    fn run(message: impl std::fmt::Display) -> Self {
        Self {
            message: message.to_string(),
            code: 1,
        }
    }
}

/// Runs the command.
pub fn dispatch(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        None => run::run(RunArgs {
            scenario: None,
            common: ScenarioArgs {
                set: Vec::new(),
                replicas: None,
            },
            threads: None,
            out: None,
            quiet: false,
            shard: None,
            fresh: false,
            check: None,
        }),
        Some(Command::Run(a)) => run::run(a),
        Some(Command::Check(a)) => check::check(a),
        Some(Command::Bench(a)) => bench::bench(a),
        Some(Command::Plugins { name }) => plugins::plugins(name.as_deref()),
        Some(Command::Example { name }) => example::example(name.as_deref()),
        Some(Command::Merge(a)) => merge::merge(a),
        Some(Command::Plot { dir }) => merge::plot(&dir),
        Some(Command::Snapshot(a)) => snapshot::snapshot(a),
        Some(Command::Slurm(a)) => slurm::slurm(a),
    }
}

impl ScenarioArgs {
    fn overrides(&self) -> Result<Vec<Override>, Failure> {
        let mut list = Vec::new();
        for s in &self.set {
            list.push(Override::parse(s).map_err(Failure::input)?);
        }
        if let Some(n) = self.replicas {
            list.push(Override::from_option(
                format!("--replicas {n}"),
                "run.replicas",
                toml::Value::Integer(n as i64),
            ));
        }
        Ok(list)
    }

    /// The study in `scenario` (default: the embedded quick start).
    fn study(&self, scenario: Option<&std::path::Path>) -> Result<Study, Failure> {
        let overrides = self.overrides()?;
        match scenario {
            Some(path) => Study::load_file(path, &overrides),
            None => {
                let name = "quickstart";
                let text = discflow_scenarios::embedded::get(name).unwrap_or_default();
                Study::load_text(&format!("<embedded {name}>"), text, &overrides)
            }
        }
        .map_err(Failure::input)
    }

    /// The base system of `scenario` or of an embedded scenario (its sweep,
    /// if any, left out).
    fn system(
        &self,
        scenario: Option<&std::path::Path>,
        embedded: &str,
    ) -> Result<LoadedScenario, Failure> {
        let overrides = self.overrides()?;
        match scenario {
            Some(path) => discflow_scenarios::load_file(path, &overrides),
            None => discflow_scenarios::load_embedded(embedded, &overrides),
        }
        .map_err(Failure::input)
    }
}
