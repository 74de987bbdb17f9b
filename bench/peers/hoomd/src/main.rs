//! hoomd-rs on discflow's hard-disc benchmark: N = 2048 discs of diameter 1
//! in a periodic square box at area fraction PHI, started on the same square
//! lattice (side/46 spacing), Translate moves uniform in a disc of radius
//! 0.05, hard-core acceptance (HardSphere through PairwiseCutoff), a VecCell
//! neighbour structure, one thread (Sweep, not ParallelSweep).
//!
//! usage: hoomd-peer PHI [WARMUP_SWEEPS] [TIMED_SWEEPS] [REPEAT]
//! prints trial moves per second, the median of REPEAT timings.

use std::time::Instant;

use hoomd_geometry::shape::Rectangle;
use hoomd_interaction::{PairwiseCutoff, pairwise::HardSphere};
use hoomd_mc::{Sweep, Translate, Trial};
use hoomd_microstate::{Body, Microstate, boundary::Periodic};
use hoomd_simulation::macrostate::Isothermal;
use hoomd_spatial::VecCell;
use hoomd_vector::Cartesian;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().collect();
    let phi: f64 = args.get(1).ok_or("usage: hoomd-peer PHI [WARMUP] [SWEEPS] [REPEAT]")?.parse()?;
    let warmup: u64 = args.get(2).map_or(Ok(1000), |s| s.parse())?;
    let sweeps: u64 = args.get(3).map_or(Ok(2000), |s| s.parse())?;
    let repeat: usize = args.get(4).map_or(Ok(3), |s| s.parse())?;

    let n = 2048usize;
    let side = (n as f64 * std::f64::consts::FRAC_PI_4 / phi).sqrt();
    let spacing = side / 46.0;
    let square = Rectangle::with_equal_edges(side.try_into()?);
    let cells = VecCell::builder().nominal_search_radius(1.0.try_into()?).build();
    let mut microstate = Microstate::builder()
        .boundary(Periodic::new(1.0, square)?)
        .spatial_data(cells)
        .seed(11)
        .try_build()?;
    // the same lattice as discflow's Lattice placement: rows from the top down
    let mut placed = 0;
    'rows: for row in 0..46 {
        for col in 0..46 {
            if placed == n {
                break 'rows;
            }
            let x = -0.5 * side + (col as f64 + 0.5) * spacing;
            let y = 0.5 * side - 0.5 - row as f64 * spacing;
            microstate.add_body(Body::point(Cartesian::from([x, y])))?;
            placed += 1;
        }
    }
    let hamiltonian = PairwiseCutoff(HardSphere { diameter: 1.0 });
    let macrostate = Isothermal { temperature: 1.0 };
    let mut sweep = Sweep(Translate::with_maximum_distance(0.05.try_into()?));

    for _ in 0..warmup {
        sweep.apply(&mut microstate, &hamiltonian, &macrostate);
        microstate.increment_step();
    }
    let mut rates = Vec::new();
    for _ in 0..repeat {
        let start = Instant::now();
        let mut accepted = 0u64;
        for _ in 0..sweeps {
            let c = sweep.apply(&mut microstate, &hamiltonian, &macrostate);
            accepted += c.accepted;
            microstate.increment_step();
        }
        let secs = start.elapsed().as_secs_f64();
        let trials = (n as u64 * sweeps) as f64;
        rates.push(trials / secs);
        eprintln!("acceptance {:.3}", accepted as f64 / trials);
    }
    rates.sort_by(f64::total_cmp);
    let median = rates[rates.len() / 2];
    println!(
        "hoomd-rs hard discs phi = {phi}: {:.2} M trial moves/s on one thread ({:.1} ns each; median of {repeat})",
        median / 1e6,
        1e9 / median
    );
    Ok(())
}
