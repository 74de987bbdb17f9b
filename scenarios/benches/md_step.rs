//! One molecular-dynamics step of the paper MD hopper: N = 2048, round
//! obstacle at H = 12, dt = 1e-3, after the lattice has collapsed into a
//! pile (warm-up at 10 × dt).
//!
//! `cargo bench -p discflow-scenarios --bench md_step`

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use discflow_core::rng::run_seed;
use discflow_scenarios::{Override, load_embedded, replica};

fn md_step(c: &mut Criterion) {
    let loaded = load_embedded("bench-md-hopper", &[]).expect("embedded scenario loads");
    let fast_dt =
        Override::parse(&format!("model.dt={}", 10.0 * loaded.plan.step_time)).expect("override");
    let fast = load_embedded("bench-md-hopper", &[fast_dt]).expect("embedded scenario loads");
    let seed = run_seed(loaded.scenario.seed, 0, 0);
    let mut warm = replica::engine(&fast, seed).expect("engine builds");
    warm.advance(fast.plan.warmup).expect("warm-up runs");
    let mut engine = replica::engine_for(&loaded, warm.world, seed).expect("engine builds");
    let n = engine.world.len() as u64;
    let mut group = c.benchmark_group("molecular_dynamics");
    group.throughput(Throughput::Elements(n));
    group.bench_function("paper_hopper_step_n2048", |b| {
        b.iter(|| engine.advance(1).expect("step runs"))
    });
    group.finish();
}

criterion_group!(benches, md_step);
criterion_main!(benches);
