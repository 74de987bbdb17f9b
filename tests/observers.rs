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

#[test]
fn a_beverloo_study_fits_its_sweep_and_draws_the_fit() {
    // the Tetris study on a short hopper with short windows: both analyses
    // of the file (β fixed and free) fit the six widths
    let sets = [
        "particles.0.count=300",
        "boundaries.0.height=30",
        "run.warmup=200",
        "run.measure=2000",
        "run.replicas=2",
    ];
    let out = run("studies/beverloo-tetris.toml", &sets);
    let text = std::fs::read_to_string(out.path().join("summary.json")).unwrap();
    let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
    let points = summary["points"].as_array().unwrap();
    for (key, beta_free) in [("BeverlooFit", false), ("BeverlooFit_2", true)] {
        let a = &summary["analyses"][key];
        assert_eq!(a["x"], "boundaries.0.orifice", "{a}");
        let fits = a["fits"].as_array().unwrap();
        assert_eq!(fits.len(), 1, "one curve: only the width is swept");
        let f = &fits[0];
        // every point flowed, and each enters the fit with its own numbers
        let widths: Vec<f64> = points
            .iter()
            .map(|p| p["params"]["boundaries.0.orifice"].as_f64().unwrap())
            .collect();
        assert_eq!(f["w"], serde_json::json!(widths));
        for (p, j) in points.iter().zip(f["J"].as_array().unwrap()) {
            assert_eq!(&p["flow_rate"]["mean"], j);
        }
        assert_eq!(f["dof"], 6 - if beta_free { 3 } else { 2 });
        assert!(f["C"].as_f64().unwrap() > 0.0, "{f}");
        assert!(f["k_stderr"].as_f64().unwrap() > 0.0, "{f}");
        assert_eq!(f["beta_stderr"].is_null(), !beta_free, "{f}");
        // the model line ends on the data's largest width at the law's value
        let (cw, cj) = (
            f["curve_w"].as_array().unwrap(),
            f["curve_J"].as_array().unwrap(),
        );
        let (c, k, beta) = (
            f["C"].as_f64().unwrap(),
            f["k"].as_f64().unwrap(),
            f["beta"].as_f64().unwrap(),
        );
        let last = cw.last().unwrap().as_f64().unwrap();
        assert_eq!(last, 12.0);
        let want = c * (last - k).powf(beta);
        assert!((cj.last().unwrap().as_f64().unwrap() - want).abs() < 1e-12 * want);
    }
    for f in [
        "beverloo.png",
        "beverloo.svg",
        "beverloo_2.png",
        "beverloo_2.svg",
    ] {
        assert!(out.path().join(f).exists(), "{f}");
    }
    let svg = std::fs::read_to_string(out.path().join("beverloo.svg")).unwrap();
    assert!(svg.contains("J (per cycle)") && svg.contains("orifice width w"));
}
