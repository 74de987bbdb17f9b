//! One Monte Carlo position-update cycle of the paper system: N = 2048,
//! round obstacle at H = 13.5, alpha = 0.333 (after a warm-up, so the
//! hopper bottom is jammed as in production); and one of the periodic hard
//! discs at area fraction 0.70 (uniform-disc moves, the hoomd-rs comparison).
//!
//! `cargo bench -p discflow-scenarios --bench mc_cycle`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use discflow_core::rng::run_seed;
use discflow_scenarios::{load_embedded, replica};

fn mc_cycle(c: &mut Criterion) {
    let mut group = c.benchmark_group("monte_carlo");
    for (scenario, name) in [
        ("bench-tetris-hopper", "paper_hopper_cycle_n2048"),
        ("bench-hard-disc-070", "hard_discs_070_cycle_n2048"),
    ] {
        let loaded = load_embedded(scenario, &[]).expect("embedded scenario loads");
        let mut engine =
            replica::engine(&loaded, run_seed(loaded.scenario.seed, 0, 0)).expect("engine builds");
        engine.advance(loaded.plan.warmup).expect("warm-up runs");
        group.throughput(Throughput::Elements(engine.world.len() as u64));
        group.bench_function(name, |b| b.iter(|| engine.advance(1).expect("cycle runs")));
    }
    group.finish();
}

criterion_group!(benches, mc_cycle);
criterion_main!(benches);
