//! `discflow run`.

use std::path::PathBuf;

use discflow_scenarios::results::{MeanErr, Summary};
use discflow_scenarios::{ProgressMode, RunError, RunOptions, Shard, Study, runner};

use super::{Failure, RunArgs};

pub(super) fn run(args: RunArgs) -> Result<(), Failure> {
    let shard = args
        .shard
        .as_deref()
        .map(Shard::parse)
        .transpose()
        .map_err(Failure::input)?;
    let study = args.common.study(args.scenario.as_deref())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("results").join(&study.name));
    let threads = args.threads.map(|t| t as usize);
    let first = &study.runs[0].loaded;
    let unit = first.model_info().time_unit;
    let tasks = study.tasks();
    let mine = shard.map_or(tasks.len(), |s| {
        (0..tasks.len()).filter(|k| s.owns(*k)).count()
    });
    if !args.quiet {
        let workers =
            threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
        let what = if study.is_single() {
            format!(
                "{} {}, {} replica{} × ({} + {}) {unit}s",
                first.particle_count(),
                first.model_info().particles(),
                mine,
                plural(mine),
                first.scenario.run.warmup,
                first.scenario.run.measure
            )
        } else {
            format!(
                "{} point{}, {} run set{}, {} replica{}{}",
                study.points.len(),
                plural(study.points.len()),
                study.runs.len(),
                plural(study.runs.len()),
                mine,
                plural(mine),
                shard.map_or(String::new(), |s| format!(
                    " (shard {}/{} of {})",
                    s.index,
                    s.count,
                    tasks.len()
                ))
            )
        };
        eprintln!(
            "discflow: {} — {what}, {workers} thread{} → {}",
            study.name,
            plural(workers),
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
        shard,
        fresh: args.fresh,
        check_every: args.check,
        figures: Some(discflow_figures::draw),
        counter: None,
    };
    let summary = runner::run(&study, &opts).map_err(|e| match e {
        RunError::Scenario(_) => Failure::input(e),
        RunError::Interrupted { .. } => Failure {
            message: e.to_string(),
            code: 130,
        },
        other => Failure::run(other),
    })?;
    match summary {
        Some(summary) => {
            print_summary(&study, &summary);
            println!("results: {}", out.join("summary.json").display());
        }
        None => println!(
            "shard done: {mine} replicas in {}; combine all shards with `discflow merge DIR... --out DIR`",
            out.display()
        ),
    }
    Ok(())
}

fn plural(n: usize) -> &'static str {
    if n == 1 { "" } else { "s" }
}

fn show(m: &MeanErr, digits: usize) -> String {
    match (m.mean, m.stderr) {
        (Some(v), Some(e)) => format!("{v:.digits$} ± {e:.digits$}"),
        (Some(v), None) => format!("{v:.digits$} (no error bar: one replica)"),
        _ => "undefined (every replica clogged)".to_string(),
    }
}

/// Prints a study's results: one line for a single system, a table for a
/// sweep, then what its analyses say.
pub(super) fn print_summary(study: &Study, summary: &Summary) {
    print_points(study, summary);
    for (a, key) in study.keyed_analyses() {
        let Some(result) = summary.analyses.get(&key) else {
            continue;
        };
        if let Some(e) = result.get("error").and_then(|e| e.as_str()) {
            eprintln!("warning: analysis {key}: {e}");
        }
        for line in a.describe(result) {
            println!("{key}: {line}");
        }
    }
}

/// "1 replica", "4 replicas".
fn replicas(n: u32) -> String {
    if n == 1 {
        "1 replica".into()
    } else {
        format!("{n} replicas")
    }
}

fn print_points(study: &Study, summary: &Summary) {
    let unit = &summary.time_unit;
    if study.is_single() {
        let p = &summary.points[0];
        println!(
            "{}: flow rate J = {} per {unit} ({}, {} clogged)",
            summary.scenario,
            show(&p.flow_rate, 5),
            replicas(p.runs),
            p.clogged
        );
        return;
    }
    let mut header: Vec<String> = summary.sweep.clone();
    header.push(format!("J (per {unit})"));
    header.push("clogged".into());
    if study.normalize.is_some() {
        header.push("J/J_o".into());
    }
    for c in &study.companions {
        header.push(c.label().to_string());
        if study.normalize.is_some() {
            header.push(format!("{}/J_o", c.label()));
        }
    }
    let mut rows = vec![header];
    for p in &summary.points {
        let mut row: Vec<String> = summary
            .sweep
            .iter()
            .map(|k| discflow_scenarios::outputs::cell_json(p.params.get(k)))
            .collect();
        row.push(show(&p.flow_rate, 5));
        row.push(format!("{}/{}", p.clogged, p.runs));
        if let Some(n) = &p.normalized {
            row.push(show(n, 3));
        }
        for c in &study.companions {
            match p.companions.get(&c.name) {
                Some(s) => {
                    row.push(show(&s.flow_rate, 5));
                    if let Some(n) = &s.normalized {
                        row.push(show(n, 3));
                    }
                }
                None => row.push(String::new()),
            }
        }
        rows.push(row);
    }
    for (k, r) in summary.references.iter().enumerate() {
        let params: Vec<String> = r
            .params
            .iter()
            .filter(|(k, _)| summary.sweep.contains(k))
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        println!(
            "reference {k} (J_o{}): {} per {unit} ({}, {} clogged)",
            if params.is_empty() {
                String::new()
            } else {
                format!(", {}", params.join(", "))
            },
            show(&r.flow_rate, 5),
            replicas(r.runs),
            r.clogged
        );
    }
    let widths: Vec<usize> = (0..rows[0].len())
        .map(|c| {
            rows.iter()
                .map(|r| r.get(c).map_or(0, |s| s.chars().count()))
                .max()
                .unwrap_or(0)
        })
        .collect();
    for r in rows {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(c, s)| format!("{s:<w$}", w = widths[c]))
            .collect();
        println!("{}", line.join("  ").trim_end());
    }
}
