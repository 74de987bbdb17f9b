//! Scenarios built into the program, so that `discflow` runs with no file.

const QUICKSTART: &str = include_str!("../quickstart.toml");
const PAPER_HOPPER: &str = include_str!("../paper-hopper.toml");
const BENCH_TETRIS: &str = include_str!("../bench/tetris-hopper.toml");
const BENCH_MD: &str = include_str!("../bench/md-hopper.toml");
const BENCH_DISC_070: &str = include_str!("../bench/hard-disc-070.toml");
const BENCH_DISC_045: &str = include_str!("../bench/hard-disc-045.toml");
const BENCH_MD_BOX: &str = include_str!("../bench/md-box.toml");
const BENCH_MD_FLOW: &str = include_str!("../bench/md-hopper-flow.toml");
const BENCH_MD_FRICTION: &str = include_str!("../bench/md-hopper-friction.toml");
const BENCH_LATTICE: &str = include_str!("../bench/lattice-tetris-hopper.toml");

const ALL: [(&str, &str); 10] = [
    ("quickstart", QUICKSTART),
    ("paper-hopper", PAPER_HOPPER),
    ("bench-tetris-hopper", BENCH_TETRIS),
    ("bench-md-hopper", BENCH_MD),
    ("bench-hard-disc-070", BENCH_DISC_070),
    ("bench-hard-disc-045", BENCH_DISC_045),
    ("bench-md-box", BENCH_MD_BOX),
    ("bench-md-hopper-flow", BENCH_MD_FLOW),
    ("bench-md-hopper-friction", BENCH_MD_FRICTION),
    ("bench-lattice-tetris-hopper", BENCH_LATTICE),
];

/// The benchmark systems of `discflow bench`, by short name.
pub const BENCHMARKS: [(&str, &str); 8] = [
    ("hard-disc-070", "bench-hard-disc-070"),
    ("hard-disc-045", "bench-hard-disc-045"),
    ("tetris-hopper", "bench-tetris-hopper"),
    ("md-box", "bench-md-box"),
    ("md-hopper", "bench-md-hopper"),
    ("md-hopper-flow", "bench-md-hopper-flow"),
    ("md-hopper-friction", "bench-md-hopper-friction"),
    ("lattice-tetris-hopper", "bench-lattice-tetris-hopper"),
];

/// The text of an embedded scenario.
pub fn get(name: &str) -> Option<&'static str> {
    ALL.iter().find(|(n, _)| *n == name).map(|(_, t)| *t)
}

/// Names of the embedded scenarios.
pub fn names() -> Vec<&'static str> {
    ALL.iter().map(|(n, _)| *n).collect()
}
