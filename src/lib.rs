//! # discflow
//!
//! Discs flowing through hoppers: the stochastic Tetris-like model and
//! frictionless soft-disc molecular dynamics, with hoppers and obstacles as
//! boundary plugins and scenario files that compose everything.
//!
//! This crate is the command-line program ([`cli`]) and a facade over the
//! workspace:
//!
//! - [`core`](crate::core) — engine, particle store, grid, RNG streams, plugin traits;
//! - [`models`] — Monte Carlo dynamics, proposals, acceptance rules, placements;
//! - [`boundaries`] — hopper, obstacles, exits, reinjection;
//! - [`observers`] — measurements;
//! - [`scenarios`] — scenario files, the ensemble runner, result files;
//! - [`figures`] — the figures of a study, and snapshots.
//!
//! Run a scenario from Rust:
//!
//! ```no_run
//! use discflow::scenarios::{ProgressMode, RunOptions, Study, runner};
//!
//! let study = Study::load_file("hopper.toml".as_ref(), &[]).expect("valid scenario");
//! let opts = RunOptions {
//!     progress: ProgressMode::Quiet,
//!     figures: Some(discflow::figures::draw),
//!     ..RunOptions::new("results/hopper")
//! };
//! let summary = runner::run(&study, &opts).expect("run").expect("a whole study has a summary");
//! println!("{:?}", summary.points[0].flow_rate);
//! ```

pub mod cli;

pub use discflow_boundaries as boundaries;
pub use discflow_core as core;
pub use discflow_figures as figures;
pub use discflow_models as models;
pub use discflow_observers as observers;
pub use discflow_scenarios as scenarios;
