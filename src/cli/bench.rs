//! `discflow bench`: throughput of the inner loops, one thread.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use discflow_core::rng::run_seed;
use discflow_scenarios::{LoadedScenario, Override, replica};

use super::{Failure, ScenarioArgs};

#[derive(Debug, Args)]
pub(super) struct BenchArgs {
    /// A scenario to time instead of the built-in benchmarks.
    scenario: Option<PathBuf>,
    /// Which built-in benchmark: tetris (the paper hopper, Monte Carlo), md
    /// (the paper hopper, molecular dynamics), all.
    #[arg(long, default_value = "all", value_parser = ["tetris", "md", "all"])]
    system: String,
    /// Timed steps per repetition (default: the scenario's run.measure).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    cycles: Option<u64>,
    /// Timed repetitions; the median is reported.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    #[command(flatten)]
    common: ScenarioArgs,
}

pub(super) fn bench(args: BenchArgs) -> Result<(), Failure> {
    let names: Vec<&str> = match (&args.scenario, args.system.as_str()) {
        (Some(_), _) => vec![""],
        (None, "tetris") => vec!["bench-tetris-hopper"],
        (None, "md") => vec!["bench-md-hopper"],
        _ => vec!["bench-tetris-hopper", "bench-md-hopper"],
    };
    for name in names {
        let loaded = args.common.system(args.scenario.as_deref(), name)?;
        one(&args, &loaded)?;
    }
    Ok(())
}

fn one(args: &BenchArgs, loaded: &LoadedScenario) -> Result<(), Failure> {
    let model = loaded.scenario.model.typetag_name();
    let md = model == "MolecularDynamics";
    let (unit, what) = if md {
        ("particle-steps", "steps")
    } else {
        ("trial moves", "cycles")
    };
    let steps = args.cycles.unwrap_or(loaded.plan.measure);
    let seed = run_seed(loaded.scenario.seed, 0, 0);
    let fail = |e: discflow_core::Error| Failure::input(format!("{}: {e}", loaded.source.file));
    // Molecular dynamics warms up at 10 × dt: the lattice must collapse into a
    // pile before the timing means anything.
    let warm = if md {
        let dt = loaded.plan.step_time;
        let mut overrides = args.common.overrides()?;
        overrides.push(Override::from_option(
            "bench warm-up",
            "model.dt",
            toml::Value::Float(10.0 * dt),
        ));
        let text = &loaded.source.text;
        let fast = discflow_scenarios::load_text(&loaded.source.file, text, &overrides)
            .map_err(Failure::input)?;
        let mut e = replica::engine(&fast, seed).map_err(fail)?;
        e.advance(fast.plan.warmup).map_err(Failure::run)?;
        replica::engine_for(loaded, e.world, seed).map_err(fail)?
    } else {
        let mut e = replica::engine(loaded, seed).map_err(fail)?;
        e.advance(loaded.plan.warmup).map_err(Failure::run)?;
        e
    };
    let mut engine = warm;
    eprintln!(
        "{}: {} discs, warm-up {} {}s, then {} × {steps} timed {what} on one thread",
        loaded.scenario.name,
        engine.world.len(),
        loaded.scenario.run.warmup,
        loaded.scenario.model.time_unit(),
        args.repeat
    );
    let mut rates = Vec::new();
    for _ in 0..args.repeat {
        let start = Instant::now();
        engine.advance(steps).map_err(Failure::run)?;
        let secs = start.elapsed().as_secs_f64();
        let work = (engine.world.particles().active_count() as u64 * steps) as f64;
        rates.push(work / secs);
    }
    rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    println!(
        "{}: {:.2} M {unit}/s on one thread ({:.1} ns each; median of {}, range {:.2}–{:.2} M/s)",
        loaded.scenario.name,
        median / 1e6,
        1e9 / median,
        rates.len(),
        rates[0] / 1e6,
        rates[rates.len() - 1] / 1e6
    );
    Ok(())
}
