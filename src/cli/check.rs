//! `discflow check`: validate a scenario and try its initial placement.

use discflow_core::rng::run_seed;
use discflow_scenarios::replica;

use super::{CheckArgs, Failure};

pub(super) fn check(args: CheckArgs) -> Result<(), Failure> {
    let loaded = args.common.load(Some(&args.scenario))?;
    let seed = run_seed(loaded.scenario.seed, 0, 0);
    let world = replica::initial_world(&loaded, seed)
        .map_err(|e| Failure::input(loaded.source.error(&e.field, e.message, &loaded.overrides)))?;
    let area: f64 = world
        .particles()
        .diameter
        .iter()
        .map(|d| std::f64::consts::FRAC_PI_4 * d * d)
        .sum();
    let s = &loaded.scenario;
    println!(
        "ok: {} ({}): {} discs placed for replica 0 (disc area {:.1} d²), {} replica{} × ({} + {}) {}s",
        loaded.source.file,
        s.name,
        world.len(),
        area,
        s.run.replicas,
        if s.run.replicas == 1 { "" } else { "s" },
        s.run.warmup,
        s.run.measure,
        s.model.time_unit()
    );
    Ok(())
}
