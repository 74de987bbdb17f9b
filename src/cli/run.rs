//! `discflow run`.

use std::path::PathBuf;

use discflow_scenarios::{ProgressMode, RunError, RunOptions, runner};

use super::{Failure, RunArgs};

pub(super) fn run(args: RunArgs) -> Result<(), Failure> {
    let loaded = args.common.load(args.scenario.as_deref())?;
    let s = &loaded.scenario;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&s.name));
    let threads = args.threads.map(|t| t as usize);
    let unit = s.model.time_unit();
    if !args.quiet {
        eprintln!(
            "discflow: {} — {} discs, {} replica{} × ({} + {}) {}s, {} thread{} → {}",
            s.name,
            loaded.particle_count(),
            s.run.replicas,
            if s.run.replicas == 1 { "" } else { "s" },
            s.run.warmup,
            s.run.measure,
            unit,
            threads.unwrap_or_else(rayon_threads),
            if threads.unwrap_or_else(rayon_threads) == 1 {
                ""
            } else {
                "s"
            },
            out.display()
        );
    }
    let opts = RunOptions {
        out: out.clone(),
        threads,
        progress: if args.quiet {
            ProgressMode::Quiet
        } else {
            ProgressMode::Auto
        },
    };
    let summary = runner::run(&loaded, &opts).map_err(|e| match e {
        RunError::Scenario(_) => Failure::input(e),
        other => Failure::run(other),
    })?;
    for p in &summary.points {
        let rate = match (p.flow_rate.mean, p.flow_rate.stderr) {
            (Some(m), Some(e)) => format!("{m:.5} ± {e:.5}"),
            (Some(m), None) => format!("{m:.5} (one replica: no error bar)"),
            _ => "undefined (every replica clogged)".to_string(),
        };
        println!(
            "{}: flow rate J = {rate} per {unit} ({} replicas, {} clogged)",
            s.name, p.runs, p.clogged
        );
    }
    println!("results: {}", out.join("summary.json").display());
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
