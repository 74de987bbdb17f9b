//! A move rule from a user's own crate (`tests/plugins/uniform-square`),
//! named in a scenario file, with no change to any discflow crate.

// Linking the crate is what registers its plugins with typetag.
use uniform_square as _;

use discflow::core::{Event, ParticleState};
use discflow::scenarios::{self, replica};

const SCENARIO: &str = r#"
name = "user-move"
seed = 5

[[particles]]
count = 200
diameter = 1.0

[[boundaries]]
type = "Hopper"
height = 30.0
angle = 0.3

[model]
type = "MonteCarlo"
proposal = { type = "UniformSquare", half = 0.05, drift = 0.02 }
"#;

#[test]
fn a_scenario_runs_a_proposal_from_another_crate() {
    let loaded = scenarios::load_text("user.toml", SCENARIO, &[]).unwrap_or_else(|e| panic!("{e}"));
    let mut engine = replica::engine(&loaded, 1).unwrap();
    let mut egress = 0;
    for _ in 0..3000 {
        egress += engine
            .step_once()
            .unwrap()
            .iter()
            .filter(|e| matches!(e, Event::Egress { .. }))
            .count();
    }
    assert!(egress > 20, "the drift should drain the hopper ({egress})");
    assert!(engine.world.find_overlap().is_none());
    assert_eq!(
        engine
            .world
            .particles()
            .state
            .iter()
            .filter(|s| **s == ParticleState::Active)
            .count()
            + engine
                .world
                .particles()
                .state
                .iter()
                .filter(|s| **s == ParticleState::Waiting)
                .count(),
        200
    );
}

#[test]
fn the_user_plugin_validates_its_fields() {
    let bad = SCENARIO.replace("half = 0.05", "half = -1.0");
    let err = scenarios::load_text("user.toml", &bad, &[])
        .unwrap_err()
        .to_string();
    assert_eq!(
        err,
        "user.toml:16:38: model.proposal.half: expected a positive number, got -1"
    );
}

#[test]
fn the_user_plugin_is_in_the_catalogue() {
    assert!(
        discflow::core::registry::plugins()
            .iter()
            .any(|p| p.name == "UniformSquare")
    );
}

#[test]
fn the_discflow_command_runs_it_when_linked() {
    // What a user's own `main.rs` does: link the plugin crate, call the CLI.
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("user.toml");
    std::fs::write(
        &file,
        SCENARIO.replace("[model]", "[run]\nwarmup = 100\nmeasure = 400\n\n[model]"),
    )
    .unwrap();
    let out = dir.path().join("out");
    discflow::cli::run_args([
        "discflow",
        "run",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ])
    .unwrap_or_else(|e| panic!("{}", e.message));
    let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(summary.contains("\"scenario\": \"user-move\""), "{summary}");
}
