//! `discflow bench`: throughput of the inner loops — one thread, all
//! threads, and how the cost per particle scales with N.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use discflow_core::engine::Engine;
use discflow_core::rng::run_seed;
use discflow_scenarios::{LoadedScenario, Override, embedded, replica};

use super::{Failure, ScenarioArgs};

#[derive(Debug, Args)]
pub(super) struct BenchArgs {
    /// A scenario to time instead of the built-in benchmark systems.
    scenario: Option<PathBuf>,
    /// Built-in system: hard-disc-070, hard-disc-045, tetris-hopper, md-box,
    /// md-hopper, md-hopper-flow, md-hopper-friction, lattice-tetris-hopper,
    /// or all.
    #[arg(long, default_value = "all")]
    system: String,
    /// Timed steps (cycles or MD steps) per repetition (default: the
    /// scenario's run.measure).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    steps: Option<u64>,
    /// Timed repetitions on one thread; the median is reported.
    #[arg(long, value_name = "N", default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..))]
    repeat: u32,
    /// Threads for the sweep-throughput figure (default: all cores; 1 skips it).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    threads: Option<u32>,
    /// Also print the cost per particle for N = 512 ... 32768 (discs) and
    /// per attempted hop for 10³ ... 10⁷ sites (the lattice system).
    #[arg(long)]
    scaling: bool,
    /// Also time one MD replica of N = 16384 ... 262144 discs split over 1
    /// and 2 threads (and all cores).
    #[arg(long)]
    split: bool,
    #[command(flatten)]
    common: ScenarioArgs,
}

pub(super) fn bench(args: BenchArgs) -> Result<(), Failure> {
    let systems: Vec<&str> = if args.scenario.is_some() {
        vec![""]
    } else if args.system == "all" {
        embedded::BENCHMARKS.iter().map(|b| b.1).collect()
    } else {
        match embedded::BENCHMARKS.iter().find(|b| b.0 == args.system) {
            Some(b) => vec![b.1],
            None => {
                let names: Vec<&str> = embedded::BENCHMARKS.iter().map(|b| b.0).collect();
                return Err(Failure::input(format!(
                    "--system {}: no such benchmark; known: {}, all",
                    args.system,
                    names.join(", ")
                )));
            }
        }
    };
    let threads = args
        .threads
        .map(|t| t as usize)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    for name in systems {
        let loaded = args.common.system(args.scenario.as_deref(), name)?;
        let overrides = args.common.overrides()?;
        system(&args, &loaded, &overrides, threads)?;
    }
    if args.scaling {
        let lattice = args.system == "lattice-tetris-hopper";
        if !lattice {
            scaling(&args)?;
        }
        if lattice || args.system == "all" {
            lattice_scaling(&args)?;
        }
    }
    if args.split {
        split_scaling(&args)?;
    }
    Ok(())
}

/// An engine after the warm-up. A model with a time step warms up at 10
/// times it: the MD lattice must collapse into a pile before timing means
/// anything.
fn warm(loaded: &LoadedScenario, overrides: &[Override], seed: u64) -> Result<Engine, Failure> {
    let fail = |e: discflow_core::Error| Failure::input(format!("{}: {e}", loaded.source.file));
    if let (Some(field), Some(dt)) = (loaded.model_info().time_step, loaded.plan.step_time()) {
        let mut faster = overrides.to_vec();
        faster.push(Override::from_option(
            "bench warm-up",
            &format!("model.{field}"),
            toml::Value::Float(10.0 * dt),
        ));
        let fast = discflow_scenarios::load_text(&loaded.source.file, &loaded.source.text, &faster)
            .map_err(Failure::input)?;
        let mut e = replica::engine(&fast, seed).map_err(fail)?;
        e.advance(fast.plan.warmup_steps()).map_err(Failure::run)?;
        replica::engine_for(loaded, e.world, seed).map_err(fail)
    } else {
        let mut e = replica::engine(loaded, seed).map_err(fail)?;
        e.advance(loaded.plan.warmup_steps())
            .map_err(Failure::run)?;
        Ok(e)
    }
}

/// A pool of `t` threads (one for the figures "on one thread").
fn pool_of(t: usize) -> Result<rayon::ThreadPool, Failure> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(t)
        .build()
        .map_err(|e| Failure::run(format!("cannot start a pool of {t} thread(s): {e}")))
}

/// Work units per second of `engine` over `steps` steps.
fn rate(engine: &mut Engine, steps: u64) -> Result<f64, Failure> {
    let start = Instant::now();
    engine.advance(steps).map_err(Failure::run)?;
    let secs = start.elapsed().as_secs_f64();
    Ok((engine.world.particles().active_count() as u64 * steps) as f64 / secs)
}

fn system(
    args: &BenchArgs,
    loaded: &LoadedScenario,
    overrides: &[Override],
    threads: usize,
) -> Result<(), Failure> {
    let info = loaded.model_info();
    let (unit, what) = (info.work, info.steps);
    let steps = args.steps.unwrap_or(loaded.plan.measure_steps());
    let seed = run_seed(loaded.scenario.seed, 0, 0);
    let mut engine = warm(loaded, overrides, seed)?;
    let n = engine.world.len();
    eprintln!(
        "{}: {n} {}, warm-up {} {}s, then {} × {steps} timed {what}",
        loaded.scenario.name,
        info.particles(),
        loaded.scenario.run.warmup,
        info.time_unit,
        args.repeat
    );
    // one thread: a large replica would otherwise split its steps
    let one = pool_of(1)?;
    let mut rates = Vec::new();
    for _ in 0..args.repeat {
        rates.push(one.install(|| rate(&mut engine, steps))?);
    }
    rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    let bytes = engine.heap_bytes() as f64 / n as f64;
    println!(
        "{}: {:.2} M {unit}/s on one thread ({:.1} ns each; median of {}, range {:.2}–{:.2} M/s); {bytes:.0} bytes per particle",
        loaded.scenario.name,
        median / 1e6,
        1e9 / median,
        rates.len(),
        rates[0] / 1e6,
        rates[rates.len() - 1] / 1e6
    );
    if threads > 1 {
        // a sweep: independent replicas, one per thread, all at once
        let engines: Vec<Result<Engine, Failure>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..threads)
                .map(|t| {
                    s.spawn(move || {
                        warm(
                            loaded,
                            overrides,
                            run_seed(loaded.scenario.seed, 0, t as u64),
                        )
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err(Failure::run("a benchmark thread panicked")))
                })
                .collect()
        });
        let mut engines = engines.into_iter().collect::<Result<Vec<_>, _>>()?;
        let start = Instant::now();
        let done: Vec<Result<(), Failure>> = std::thread::scope(|s| {
            let handles: Vec<_> = engines
                .iter_mut()
                .map(|e| {
                    s.spawn(move || {
                        pool_of(1)?.install(|| e.advance(steps).map(|_| ()).map_err(Failure::run))
                    })
                })
                .collect();
            handles
                .into_iter()
                .map(|h| {
                    h.join()
                        .unwrap_or_else(|_| Err(Failure::run("a benchmark thread panicked")))
                })
                .collect()
        });
        let secs = start.elapsed().as_secs_f64();
        done.into_iter().collect::<Result<Vec<_>, _>>()?;
        let total = (threads * n) as f64 * steps as f64 / secs;
        println!(
            "{}: {:.2} M {unit}/s on {threads} threads (a sweep of {threads} replicas), parallel efficiency {:.0}%",
            loaded.scenario.name,
            total / 1e6,
            100.0 * total / (threads as f64 * median)
        );
    }
    Ok(())
}

/// Cost per particle against N for the periodic hard discs at 0.70 (Monte
/// Carlo) and the settling box (molecular dynamics), each system scaled at
/// constant density.
fn scaling(args: &BenchArgs) -> Result<(), Failure> {
    let sizes = [512usize, 1024, 2048, 4096, 8192, 16384, 32768];
    println!("\ncost per particle against N (one thread, constant density):");
    println!("{:<34}{}", "N", sizes.map(|n| format!("{n:>8}")).join(""));
    for (name, label) in [
        ("bench-hard-disc-070", "hard discs 0.70: ns per trial"),
        ("bench-md-box", "MD box: ns per particle-step"),
    ] {
        let mut row = Vec::new();
        for &n in &sizes {
            let base = discflow_scenarios::load_embedded(name, &[]).map_err(Failure::input)?;
            let scale = (n as f64 / 2048.0).sqrt();
            let mut set = vec![format!("particles.0.count={n}")];
            if base.model_info().inertial {
                set.push(format!("boundaries.0.width={}", 83.0 * scale));
                set.push(format!("boundaries.0.height={}", 40.0 * scale));
                set.push("run.warmup=300".to_string());
            } else {
                let side = (n as f64 * std::f64::consts::FRAC_PI_4 / 0.70).sqrt();
                let k = (n as f64).sqrt().ceil();
                set.push(format!("boundaries.0.width={side}"));
                set.push(format!("boundaries.0.height={side}"));
                set.push(format!("placement.spacing={}", side / k));
                set.push("run.warmup=200".to_string());
            }
            let overrides: Vec<Override> = set
                .iter()
                .map(|s| Override::parse(s))
                .collect::<Result<_, _>>()
                .map_err(Failure::input)?;
            let loaded =
                discflow_scenarios::load_embedded(name, &overrides).map_err(Failure::input)?;
            let mut engine = warm(&loaded, &overrides, 1)?;
            // about 2e7 units of work per measurement
            let steps = (2e7 / n as f64).ceil() as u64;
            let one = pool_of(1)?;
            let mut rates: Vec<f64> = (0..args.repeat.max(3))
                .map(|_| one.install(|| rate(&mut engine, steps)))
                .collect::<Result<_, _>>()?;
            rates.sort_by(f64::total_cmp);
            row.push(1e9 / rates[rates.len() / 2]);
        }
        let (lo, hi) = row
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
        println!(
            "{label:<34}{}   (largest / smallest: {:.2})",
            row.iter()
                .map(|v| format!("{v:>8.1}"))
                .collect::<Vec<_>>()
                .join(""),
            hi / lo
        );
    }
    Ok(())
}

/// The lattice Tetris model on the paper hopper scaled up: height, top,
/// obstacle and its height times one factor, so that the lattice has about
/// 10³ … 10⁷ open sites, filled as the paper's (2048 particles on its 4283
/// open sites); cost per attempted hop on one thread.
fn lattice_scaling(args: &BenchArgs) -> Result<(), Failure> {
    let targets: [f64; 5] = [1e3, 1e4, 1e5, 1e6, 1e7];
    println!(
        "
lattice Tetris, the paper hopper scaled (one thread, the paper's filling):"
    );
    println!(
        "{:<34}{}",
        "open sites",
        targets
            .map(|n| format!("{:>8}", format!("{n:.0e}")))
            .join("")
    );
    let mut row = Vec::new();
    let mut sizes = Vec::new();
    for &target in &targets {
        let s = (target / 4283.0).sqrt();
        let set = [
            format!("boundaries.0.height={}", 83.0 * s),
            format!("boundaries.1.diameter={}", 9.296 * s),
            format!("boundaries.1.height={}", 13.5 * s),
            format!("particles.0.count={}", (2048.0 / 4283.0 * target).round()),
            "run.warmup=20".to_string(),
        ];
        let overrides: Vec<Override> = set
            .iter()
            .map(|s| Override::parse(s))
            .collect::<Result<_, _>>()
            .map_err(Failure::input)?;
        let loaded = discflow_scenarios::load_embedded("bench-lattice-tetris-hopper", &overrides)
            .map_err(Failure::input)?;
        let open = loaded.sites.as_ref().map_or(0, |set| {
            (0..set.slots()).filter(|&k| set.flags(k) & 1 != 0).count()
        });
        let mut engine = warm(&loaded, &overrides, 1)?;
        let n = engine.world.len() as f64;
        // about 4e7 attempts per measurement
        let steps = (4e7 / n).ceil() as u64;
        let one = pool_of(1)?;
        let mut rates: Vec<f64> = (0..args.repeat.max(3))
            .map(|_| one.install(|| rate(&mut engine, steps)))
            .collect::<Result<_, _>>()?;
        rates.sort_by(f64::total_cmp);
        row.push(1e9 / rates[rates.len() / 2]);
        sizes.push(open);
    }
    let (lo, hi) = row
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), v| (a.min(*v), b.max(*v)));
    println!(
        "{:<34}{}",
        "(open sites, exactly)",
        sizes
            .iter()
            .map(|n| format!("{n:>8}"))
            .collect::<Vec<_>>()
            .join("")
    );
    println!(
        "{:<34}{}   (largest / smallest: {:.2})",
        "ns per attempted hop",
        row.iter()
            .map(|v| format!("{v:>8.1}"))
            .collect::<Vec<_>>()
            .join(""),
        hi / lo
    );
    Ok(())
}

/// One large MD replica split over 1 and 2 threads (and all cores, when
/// more), for N = 16,384 … 262,144 discs in the paper hopper scaled up
/// (height, obstacle size and height times sqrt(N / 2048)).
fn split_scaling(args: &BenchArgs) -> Result<(), Failure> {
    let sizes = [16_384usize, 32_768, 65_536, 131_072, 262_144];
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut pools = vec![1, 2];
    if cores > 2 {
        pools.push(cores);
    }
    println!(
        "\none MD replica split over threads (the paper hopper scaled up, dt = 0.01, after 300 time units of settling):"
    );
    let thread_pools = pools
        .iter()
        .map(|&t| pool_of(t))
        .collect::<Result<Vec<_>, _>>()?;
    let head: Vec<String> = pools.iter().map(|t| format!("{t:>2} thr M/s")).collect();
    println!("{:>8}  {}  parallel efficiency", "N", head.join("  "));
    for n in sizes {
        let s = (n as f64 / 2048.0).sqrt();
        let set = [
            format!("particles.0.count={n}"),
            format!("boundaries.0.height={}", 83.0 * s),
            format!("boundaries.1.diameter={}", 9.296 * s),
            format!("boundaries.1.height={}", 12.0 * s),
            "run.warmup=300".to_string(),
        ];
        let overrides: Vec<Override> = set
            .iter()
            .map(|s| Override::parse(s))
            .collect::<Result<_, _>>()
            .map_err(Failure::input)?;
        let loaded = discflow_scenarios::load_embedded("bench-md-hopper-flow", &overrides)
            .map_err(Failure::input)?;
        let mut engine = warm(&loaded, &overrides, 1)?;
        let steps = (2e7 / n as f64).ceil() as u64;
        // alternate the pools, best of the repetitions for each
        let mut best = vec![0.0f64; pools.len()];
        for _ in 0..args.repeat.max(3) {
            for (k, pool) in thread_pools.iter().enumerate() {
                best[k] = best[k].max(pool.install(|| rate(&mut engine, steps))?);
            }
        }
        let cells: Vec<String> = best.iter().map(|r| format!("{:>10.2}", r / 1e6)).collect();
        let efficiency: Vec<String> = pools
            .iter()
            .zip(&best)
            .skip(1)
            .map(|(t, r)| format!("{:.0}% on {t}", 100.0 * r / (*t as f64 * best[0])))
            .collect();
        println!("{n:>8}  {}  {}", cells.join("  "), efficiency.join(", "));
    }
    Ok(())
}
