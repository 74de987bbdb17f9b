//! Observers as the engine schedules them and the study combines them:
//! two observers of one type are both combined, `every` thins the
//! sampling, and every observer's declared tables and figures are written.

use discflow::scenarios::{Override, ProgressMode, RunOptions, Study, runner};

/// Runs `scenarios/<file>` with `extra` overrides, figures and all, into a
/// temporary folder.
fn run(file: &str, extra: &[&str]) -> tempfile::TempDir {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenarios")
        .join(file);
    let overrides: Vec<Override> = extra.iter().map(|s| Override::parse(s).unwrap()).collect();
    let study = Study::load_file(&path, &overrides).unwrap_or_else(|e| panic!("{e}"));
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        progress: ProgressMode::Quiet,
        figures: Some(discflow::figures::draw),
        ..RunOptions::new(out.path())
    };
    runner::run(&study, &opts).unwrap();
    out
}

fn small_hopper(extra: &[&str]) -> (tempfile::TempDir, serde_json::Value) {
    let out = run("snapshot/small-hopper.toml", extra);
    let text = std::fs::read_to_string(out.path().join("summary.json")).unwrap();
    (out, serde_json::from_str(&text).unwrap())
}

#[test]
fn two_observers_of_one_type_are_both_combined_with_their_own_files() {
    let (out, summary) = small_hopper(&[
        "observers.0={type=\"HitStatistics\", below=6.0}",
        "observers.1={type=\"HitStatistics\", below=20.0}",
    ]);
    let combined = &summary["points"][0]["observers"];
    assert_eq!(combined["HitStatistics"]["below"], 6.0);
    assert_eq!(combined["HitStatistics_2"]["below"], 20.0);
    let low = combined["HitStatistics"]["samples"].as_u64().unwrap();
    let high = combined["HitStatistics_2"]["samples"].as_u64().unwrap();
    assert!(
        low > 0 && high > low,
        "samples below 6: {low}, below 20: {high}"
    );
    // each replica file holds both, under the same keys
    let replica: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.path().join("replicas/p0000-r0000.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(replica["observers"]["HitStatistics_2"]["below"], 20.0);
    for file in [
        "ccdf-hits.csv",
        "ccdf-hits_2.csv",
        "ccdf-hits.png",
        "ccdf-hits_2.svg",
    ] {
        assert!(out.path().join(file).exists(), "{file} missing");
    }
    let table = std::fs::read_to_string(out.path().join("ccdf-hits_2.csv")).unwrap();
    let mut lines = table.lines();
    assert_eq!(lines.next(), Some("observers.0,observers.1,nu,p"));
    let first: Vec<&str> = lines.next().unwrap().rsplit(',').collect();
    assert_eq!(first[0], "1.0", "P(|n_hit| >= smallest) is 1: {table}");
}

#[test]
fn every_thins_the_sampling_of_an_observer() {
    let (_, each) = small_hopper(&["observers.0={type=\"HitStatistics\", below=20.0}"]);
    let (_, tenth) = small_hopper(&["observers.0={type=\"HitStatistics\", below=20.0, every=10}"]);
    let samples = |s: &serde_json::Value| {
        s["points"][0]["observers"]["HitStatistics"]["samples"]
            .as_u64()
            .unwrap() as f64
    };
    let ratio = samples(&tenth) / samples(&each);
    // the same replicas (the trigger draws no random numbers), sampled at
    // every tenth step: a tenth of the samples, up to the flow's fluctuations
    assert!((ratio - 0.1).abs() < 0.01, "ratio {ratio}");
    assert_eq!(
        each["points"][0]["flow_rate"], tenth["points"][0]["flow_rate"],
        "observing never changes the run"
    );
}

#[test]
fn figures_count_time_in_the_model_s_steps() {
    // the funnel example as soft discs, two points: EgressIntervals' CCDF
    // measures its lapses in MD time steps, and says so
    let sets = [
        "model={type=\"MolecularDynamics\", dt=0.01, gravity=1e-3, contact={type=\"LinearSpringDashpot\", damping=0.5}}",
        "boundaries.0.guard=inf",
        "run.warmup=100",
        "run.measure=100",
        "run.replicas=1",
        "observers.0={type=\"EgressIntervals\"}",
        "sweep={\"model.gravity\"=[1e-3, 2e-3]}",
    ];
    let out = run("examples/funnel-neck.toml", &sets);
    let svg = std::fs::read_to_string(out.path().join("ccdf-egress-intervals.svg")).unwrap();
    assert!(
        svg.contains("τ (time steps)"),
        "the axis says what τ counts"
    );
    assert!(!svg.contains("cycles"));
    let flow = std::fs::read_to_string(out.path().join("flow.svg")).unwrap();
    assert!(flow.contains("per time unit"), "J is per unit of MD time");
}
