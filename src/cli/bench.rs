//! `discflow bench`: throughput of the Monte Carlo inner loop.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use discflow_core::rng::run_seed;
use discflow_scenarios::replica;

use super::{Failure, ScenarioArgs};

#[derive(Debug, Args)]
pub(super) struct BenchArgs {
    /// Scenario to time (default: the embedded paper-hopper benchmark).
    scenario: Option<PathBuf>,
    /// Timed cycles (default: the scenario's run.measure).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    cycles: Option<u64>,
    /// Timed repetitions; the median is reported.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    #[command(flatten)]
    common: ScenarioArgs,
}

pub(super) fn bench(args: BenchArgs) -> Result<(), Failure> {
    let loaded = args
        .common
        .system(args.scenario.as_deref(), "bench-tetris-hopper")?;
    let cycles = args.cycles.unwrap_or(loaded.plan.measure);
    let seed = run_seed(loaded.scenario.seed, 0, 0);
    let mut engine = replica::engine(&loaded, seed)
        .map_err(|e| Failure::input(format!("{}: {e}", loaded.source.file)))?;
    let n = engine.world.len();
    eprintln!(
        "{}: {} discs; warm-up {} cycles, then {} × {} timed cycles on one thread",
        loaded.scenario.name, n, loaded.plan.warmup, args.repeat, cycles
    );
    engine.advance(loaded.plan.warmup).map_err(Failure::run)?;
    let mut rates = Vec::new();
    for _ in 0..args.repeat {
        let start = Instant::now();
        engine.advance(cycles).map_err(Failure::run)?;
        let secs = start.elapsed().as_secs_f64();
        let trials = (engine.world.particles().active_count() as u64 * cycles) as f64;
        rates.push(trials / secs);
    }
    rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    println!(
        "{}: {:.2} M trial moves/s on one thread ({:.1} ns per trial; median of {}, range {:.2}–{:.2} M/s)",
        loaded.scenario.name,
        median / 1e6,
        1e9 / median,
        rates.len(),
        rates[0] / 1e6,
        rates[rates.len() - 1] / 1e6
    );
    Ok(())
}
