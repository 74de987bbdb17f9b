//! Scenarios built into the program, so that `discflow` runs with no file.

const QUICKSTART: &str = include_str!("../quickstart.toml");
const PAPER_HOPPER: &str = include_str!("../paper-hopper.toml");
const BENCH_TETRIS: &str = include_str!("../bench/tetris-hopper.toml");
const BENCH_MD: &str = include_str!("../bench/md-hopper.toml");

const ALL: [(&str, &str); 4] = [
    ("quickstart", QUICKSTART),
    ("paper-hopper", PAPER_HOPPER),
    ("bench-tetris-hopper", BENCH_TETRIS),
    ("bench-md-hopper", BENCH_MD),
];

/// The text of an embedded scenario.
pub fn get(name: &str) -> Option<&'static str> {
    ALL.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Names of the embedded scenarios.
pub fn names() -> Vec<&'static str> {
    ALL.iter().map(|(n, _)| *n).collect()
}
