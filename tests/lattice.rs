//! The lattice family against exact and independent answers: the TASEP's
//! currents, the rasterisation against a brute-force scan of every site,
//! the invariants of long runs in every geometry.
//!
//! Statistical checks use replicas of fixed seeds (so they are
//! deterministic) and the standard error across them; a result within 3
//! standard errors of the exact value passes (SPEC §6).

use discflow::core::invariants::{self, Expectations};
use discflow::core::rng::run_seed;
use discflow::core::sites::{EXIT, OCCUPIED, OPEN};
use discflow::core::{DVec2, ParticleState, Site, World};
use discflow::scenarios::{self, LoadedScenario, Override, replica};

fn load(text: &str, sets: &[&str]) -> LoadedScenario {
    let overrides: Vec<Override> = sets.iter().map(|s| Override::parse(s).unwrap()).collect();
    scenarios::load_text("test.toml", text, &overrides).unwrap_or_else(|e| panic!("{e}"))
}

/// Mean and standard error of the mean.
fn mean_se(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// Asserts that `values` (one per replica) agree with `exact` within 3
/// standard errors; returns the mean and the error.
fn within_3_se(what: &str, values: &[f64], exact: f64) -> (f64, f64) {
    let (mean, se) = mean_se(values);
    eprintln!("{what}: {mean:.5} ± {se:.5} (exact {exact:.5})");
    assert!(
        (mean - exact).abs() <= 3.0 * se,
        "{what}: {mean} ± {se} over {} replicas, exact {exact} ({:.2} standard errors off)",
        values.len(),
        (mean - exact) / se
    );
    (mean, se)
}

fn expect(world: &World) -> Expectations {
    Expectations {
        hard_core: true,
        count: world.len(),
    }
}

/// A ring of `l` sites (a periodic box one site high), `n` particles
/// hopping right at rate 1, counting their hops.
fn ring(l: usize, n: usize) -> String {
    format!(
        r#"
name = "tasep-ring"
seed = 11
[[particles]]
count = {n}
diameter = 1.0
[[boundaries]]
type = "PeriodicBox"
width = {l}.0
height = 1.0
[model]
type = "LatticeMonteCarlo"
lattice = "square"
time = "continuous"
count_hops = true
proposal = {{ type = "Hops", right = 1.0 }}
[run]
warmup = 200
measure = 20000
"#
    )
}

/// The hops of every particle, summed.
fn hops(world: &World) -> i64 {
    world.particles().columns.int("hops").unwrap().iter().sum()
}

#[test]
fn tasep_on_a_ring_carries_the_exact_current() {
    // continuous time, hops one way at rate 1: the stationary measure is
    // uniform, and the current per bond is N (L - N) / (L (L - 1))
    for (l, n) in [(40usize, 12usize), (25, 20)] {
        let loaded = load(&ring(l, n), &[]);
        let (warmup, measure) = (loaded.plan.warmup_steps(), loaded.plan.measure_steps());
        let time = loaded.plan.measure_time();
        let currents: Vec<f64> = (0..8)
            .map(|r| {
                let mut e = replica::engine(&loaded, run_seed(11, 0, r)).unwrap();
                e.advance(warmup).unwrap();
                let before = hops(&e.world);
                e.advance(measure).unwrap();
                invariants::check(&e.world, expect(&e.world)).unwrap();
                (hops(&e.world) - before) as f64 / (l as f64 * time)
            })
            .collect();
        let exact = (n * (l - n)) as f64 / (l * (l - 1)) as f64;
        within_3_se(&format!("ring L = {l}, N = {n}"), &currents, exact);
    }
}

/// An open segment of `l` sites: a channel one site wide and `l` high
/// (a hopper of orifice 1 and no slope), particles hopping down at rate 1,
/// entering at the top at rate `alpha` from a reservoir, leaving at the
/// bottom with probability `beta` per hop (rate `beta`).
fn segment(l: usize, alpha: f64, beta: f64) -> String {
    format!(
        r#"
name = "tasep-open"
seed = 12
[[particles]]
count = {}
diameter = 1.0
[[boundaries]]
type = "Hopper"
height = {l}.0
orifice = 1.0
top_width = 1.0
[model]
type = "LatticeMonteCarlo"
lattice = "square"
time = "continuous"
entry_rate = {alpha}
proposal = {{ type = "Hops", down = 1.0 }}
acceptance = {{ type = "Exclusion", exit = {beta} }}
[placement]
type = "RandomSites"
inside = 0
[run]
warmup = 2000
measure = 20000
clog_time = inf
"#,
        l + 20
    )
}

/// The egress rate of replicas of an open segment.
fn open_currents(l: usize, alpha: f64, beta: f64, replicas: u64) -> Vec<f64> {
    let loaded = load(&segment(l, alpha, beta), &[]);
    let set = loaded.sites.as_ref().unwrap();
    let open = (0..set.slots())
        .filter(|&k| set.flags(k) & OPEN != 0)
        .count();
    assert_eq!(open, l, "a channel of {l} sites");
    (0..replicas)
        .map(|r| {
            let result = replica::run(
                &loaded,
                "p0000",
                r as u32,
                run_seed(12, 0, r),
                &mut |_| {},
                None,
            )
            .unwrap();
            result.flow_rate
        })
        .collect()
}

#[test]
fn open_tasep_has_its_three_phases() {
    let l = 100;
    // low density: alpha < beta, alpha < 1/2
    within_3_se("low density", &open_currents(l, 0.2, 0.7, 8), 0.2 * 0.8);
    // high density: beta < alpha, beta < 1/2
    within_3_se("high density", &open_currents(l, 0.7, 0.25, 8), 0.25 * 0.75);
    // maximal current at alpha = beta = 1: the exact finite-L current
    // (L + 2) / (2 (2L + 1)) (Derrida, Evans, Hakim, Pasquier 1993), 1/4
    // for large L
    let exact = (l + 2) as f64 / (2.0 * (2 * l + 1) as f64);
    within_3_se("maximal current", &open_currents(l, 1.0, 1.0, 8), exact);
}

#[test]
fn a_channel_of_two_sites_gives_the_hand_solved_current() {
    // two sites, alpha = beta = 1: five states' balance gives J = 2/5
    within_3_se("two sites", &open_currents(2, 1.0, 1.0, 8), 0.4);
}

/// Every stored site of a lattice against a brute-force test of the
/// scene's boundaries: open exactly when a disc of diameter `a` on it
/// overlaps no boundary, is inside the container and below its top.
fn check_raster(loaded: &LoadedScenario) {
    let set = loaded.sites.as_ref().expect("a lattice model");
    let scene = &loaded.scene;
    let a = set.spacing();
    let exit = loaded.recycler.exit();
    let top = scene.container().map_or(f64::INFINITY, |c| c.top);
    let mut open = 0;
    for row in 0..set.rows() {
        for col in set.columns(row) {
            let s = Site::new(row, col);
            let p = set.position(s);
            assert_eq!(set.locate(p), Some(s), "site {row}, {col} located back");
            let clear = scene.overlapping_boundary(p, 0.5 * a).is_none();
            let flags = set.flags(set.slot(s));
            let want_open = clear && !exit.has_left(p) && p.y < top && scene.contains(p);
            assert_eq!(flags & OPEN != 0, want_open, "site at {p}: flags {flags}");
            if flags & EXIT != 0 {
                assert!(clear && exit.has_left(p), "exit at {p}");
            }
            open += usize::from(want_open);
            // every neighbour of an open site is stored
            if want_open {
                for &d in set.directions() {
                    assert!(set.neighbour(s, d).is_some(), "{p} {d:?}");
                }
            }
        }
    }
    assert!(open > 0);
}

const HOPPER: &str = include_str!("../scenarios/lattice/lattice-tetris-hopper.toml");

#[test]
fn the_paper_hopper_and_the_cut_hopper_rasterise_site_by_site() {
    for lattice in ["triangular", "square"] {
        let l = format!("model.lattice=\"{lattice}\"");
        check_raster(&load(HOPPER, &[&l]));
        let cut = load(HOPPER, &[&l, "boundaries.0.cut=13.5"]);
        check_raster(&cut);
        // the cut hopper's exits are the first row below H
        let set = cut.sites.as_ref().unwrap();
        let h = set.spacing()
            * if lattice == "square" {
                1.0
            } else {
                0.75f64.sqrt()
            };
        let exits: Vec<f64> = (0..set.rows())
            .flat_map(|r| set.columns(r).map(move |c| Site::new(r, c)))
            .filter(|&s| set.flags(set.slot(s)) & EXIT != 0)
            .map(|s| set.position(s).y)
            .collect();
        assert!(!exits.is_empty());
        for y in exits {
            assert!(y < 13.5 && y >= 13.5 - h, "exit row at {y}");
        }
    }
}

/// A flat floor on the square lattice: the row under the floor only
/// touches it, so its sites are clear of the boundaries; only those under
/// the outlet are exits. The ones under the box's outer corners are
/// reached by a diagonal hop that passes through the corner, and are not.
#[test]
fn a_flat_floor_on_the_square_lattice_has_exits_under_its_outlet_only() {
    let text = std::fs::read_to_string("scenarios/lattice/void-hgd-hopper.toml").unwrap();
    // a floor at y = 0 (rows at 0.5 + j): the row at -0.5 touches it
    let box_ = load(
        &text,
        &[
            "boundaries.0.left=[[-1.5, 0.0], [-24.5, 0.0], [-24.5, 100.0]]",
            "boundaries.0.right=[[1.5, 0.0], [25.5, 0.0], [25.5, 100.0]]",
        ],
    );
    for loaded in [box_, load(&text, &[])] {
        check_raster(&loaded);
        let set = loaded.sites.as_ref().unwrap();
        let exits: Vec<DVec2> = (0..set.rows())
            .flat_map(|r| set.columns(r).map(move |c| Site::new(r, c)))
            .filter(|&s| set.flags(set.slot(s)) & EXIT != 0)
            .map(|s| set.position(s))
            .collect();
        let xs: Vec<f64> = exits.iter().map(|p| p.x).collect();
        assert_eq!(xs, [-1.0, 0.0, 1.0], "{exits:?}");
    }
}

/// A shipped example as a lattice model: its boundaries unchanged.
fn as_lattice(path: &str) -> LoadedScenario {
    let text = std::fs::read_to_string(path).unwrap();
    load(
        &text,
        &[
            "model={type=\"LatticeTetris\", down=1.0, side=0.5}",
            "placement={type=\"RandomSites\"}",
            "particles=[{count=200, diameter=1.0}]",
        ],
    )
}

#[test]
fn every_example_geometry_runs_as_a_lattice_and_keeps_its_invariants() {
    let mut paths: Vec<_> =
        std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/examples"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "toml"))
            .collect();
    paths.sort();
    assert!(paths.len() >= 4);
    for path in paths {
        let loaded = as_lattice(path.to_str().unwrap());
        check_raster(&loaded);
        let mut e = replica::engine(&loaded, 7).unwrap();
        let n = e.world.len();
        for _ in 0..40 {
            e.advance(25).unwrap();
            invariants::check(&e.world, expect(&e.world))
                .unwrap_or_else(|v| panic!("{}: {v}", path.display()));
        }
        assert_eq!(e.world.len(), n);
        let active = e.world.particles().active_count();
        let occupied = e
            .world
            .sites()
            .unwrap()
            .state
            .iter()
            .filter(|&&s| s & OCCUPIED != 0)
            .count();
        assert_eq!(active, occupied, "{}", path.display());
    }
}

#[test]
fn particles_that_leave_come_back_on_the_top_row_within_the_window() {
    let loaded = load(HOPPER, &["run.warmup=0"]);
    let set = loaded.sites.clone().unwrap();
    let mut e = replica::engine(&loaded, 3).unwrap();
    let (mut back, mut waited) = (0, 0);
    let top_y = (0..set.rows())
        .rev()
        .find_map(|r| {
            set.columns(r)
                .map(|c| Site::new(r, c))
                .find(|&s| set.flags(set.slot(s)) & OPEN != 0)
                .map(|s| set.position(s).y)
        })
        .unwrap();
    for _ in 0..300 {
        let events = e.step_once().unwrap().to_vec();
        for ev in events {
            match ev {
                discflow::core::Event::Reentry { particle, position } => {
                    back += 1;
                    assert_eq!(position.y, top_y, "comes back on the highest row");
                    assert!(position.x.abs() <= 83.0 / 4.0, "within |x| <= L/4");
                    assert_eq!(
                        e.world.particles().state[particle as usize],
                        ParticleState::Active
                    );
                }
                discflow::core::Event::Waiting { .. } => waited += 1,
                discflow::core::Event::Egress { position, .. } => {
                    assert!(position.y < 0.0, "left below the orifice at {position}");
                }
            }
        }
    }
    assert!(back > 100, "{back} came back, {waited} waited");
    invariants::check(&e.world, expect(&e.world)).unwrap();
}

/// A flat-bottomed box 40 wide and 60 high with a hole of width 2 (two
/// exit sites) in the middle of its floor, full of particles.
const VOID_BOX: &str = r#"
name = "void-box"
seed = 21
[[particles]]
count = 4000
diameter = 1.0
[[boundaries]]
type = "Vessel"
left = [[-1.0, 0.0], [-20.0, 0.0], [-20.0, 60.0]]
right = [[1.0, 0.0], [20.0, 0.0], [20.0, 60.0]]
[model]
type = "VoidModel"
release = 0.05
[reinjection]
type = "TopWindow"
width = 20.0
[run]
warmup = 400
measure = 16000
clog_time = inf
"#;

/// Least-squares line through `(x, y)`: slope and intercept.
fn line(points: &[(f64, f64)]) -> (f64, f64) {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), p| (a + p.0, b + p.1));
    let (mx, my) = (sx / n, sy / n);
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let slope = sxy / sxx;
    (slope, my - slope * mx)
}

#[test]
fn the_void_model_spreads_the_flow_as_the_kinematic_model_says() {
    // For a point orifice and dilute voids the downward flux at height z is
    // Gaussian in x with variance 2 b z, b = a / (4 sqrt 3) (triangular
    // lattice): measured from the particles' moves down across four
    // heights, b is the slope of the variance against z, over 2
    // as many particles as open sites: a full box
    let set = load(VOID_BOX, &[]).sites.clone().unwrap();
    let open = (0..set.slots())
        .filter(|&k| set.flags(k) & OPEN != 0)
        .count();
    let loaded = load(VOID_BOX, &[&format!("particles.0.count={open}")]);
    let h = 0.75f64.sqrt();
    let heights = [10.0, 20.0, 30.0, 40.0];
    let bottom = 0.5; // the orifice row
    let bs: Vec<f64> = (0..4)
        .map(|r| {
            let mut e = replica::engine(&loaded, run_seed(21, 0, r)).unwrap();
            e.advance(loaded.plan.warmup_steps()).unwrap();
            // per height: sum of x, of x^2, count of moves down across it
            let mut sums = vec![(0.0f64, 0.0f64, 0u64); heights.len()];
            let mut before: Vec<_> = e.world.particles().position.clone();
            for _ in 0..loaded.plan.measure_steps() {
                e.step_once().unwrap();
                let p = e.world.particles();
                for i in 0..p.len() {
                    let (a, b) = (before[i], p.position[i]);
                    // one row down, and not a particle that came back on top
                    if (a.y - b.y - h).abs() < 1e-9 {
                        for (k, &z) in heights.iter().enumerate() {
                            let line = bottom + z;
                            if a.y > line && b.y <= line {
                                let s = &mut sums[k];
                                s.0 += b.x;
                                s.1 += b.x * b.x;
                                s.2 += 1;
                            }
                        }
                    }
                }
                before.clone_from(&p.position);
            }
            invariants::check(&e.world, expect(&e.world)).unwrap();
            let points: Vec<(f64, f64)> = heights
                .iter()
                .zip(&sums)
                .map(|(&z, &(sx, sxx, n))| {
                    assert!(n > 500, "{n} moves across z = {z}");
                    let mean = sx / n as f64;
                    (z, sxx / n as f64 - mean * mean)
                })
                .collect();
            line(&points).0 / 2.0
        })
        .collect();
    within_3_se("void model b", &bs, 1.0 / (4.0 * 3f64.sqrt()));
}

/// The Kob–Andersen gas on a 40 × 40 torus: `n` particles, field `g`,
/// `empty` empty neighbours needed; the current down per site of replicas.
fn ka_currents(n: usize, g: f64, empty: u32, replicas: u64) -> Vec<f64> {
    let text = format!(
        r#"
name = "ka"
seed = 31
[[particles]]
count = {n}
diameter = 1.0
[[boundaries]]
type = "PeriodicBox"
width = 40.0
height = 40.0
[model]
type = "KobAndersen"
field = {g}
empty = {empty}
[run]
warmup = 300
measure = 3000
clog_time = inf
replicas = {replicas}
[[observers]]
type = "LatticeCurrent"
"#
    );
    let loaded = load(&text, &[]);
    (0..replicas)
        .map(|r| {
            let result = replica::run(
                &loaded,
                "p0000",
                r as u32,
                run_seed(31, 0, r),
                &mut |_| {},
                None,
            )
            .unwrap();
            result.observers["LatticeCurrent"]["current"]
                .as_f64()
                .unwrap()
        })
        .collect()
}

#[test]
fn a_driven_lattice_gas_on_a_torus_carries_the_exact_current() {
    // without the constraint (empty = 0) it is an exclusion process with
    // translation-invariant rates: every configuration of N particles on V
    // sites is equally likely, so the current down per site is the bias
    // tanh(g / 2) (weights e^g down, e^-g up, 1 sideways) times
    // N (V - N) / (V (V - 1))
    let (v, n, g) = (1600.0f64, 800usize, 1.0f64);
    let exact = (g / 2.0).tanh() * n as f64 * (v - n as f64) / (v * (v - 1.0));
    within_3_se("driven exclusion", &ka_currents(n, g, 0, 6), exact);
}

#[test]
fn the_kob_andersen_current_is_not_monotone_in_the_field_at_intermediate_density() {
    // Bolshak et al.: at intermediate density the current first grows with
    // the field, then falls as hops sideways (which let particles get past
    // each other) become rare
    let at = |g: f64| mean_se(&ka_currents(800, g, 2, 4));
    let (weak, strong, extreme) = (at(1.0), at(4.0), at(8.0));
    eprintln!("KA at rho = 1/2: J(1) = {weak:?}, J(4) = {strong:?}, J(8) = {extreme:?}");
    let apart = |a: (f64, f64), b: (f64, f64)| (a.0 - b.0) / (a.1 * a.1 + b.1 * b.1).sqrt();
    assert!(
        apart(strong, weak) > 3.0,
        "the current grows from g = 1 to 4"
    );
    assert!(apart(strong, extreme) > 3.0, "and falls from g = 4 to 8");
}

/// A closed box 20 columns (of √2) wide and 40 high, 600 elongated
/// particles dropped in loosely, tapped: the density of its lower part,
/// observed after every rest, for `replicas` replicas.
fn compaction(replicas: u32) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let text = format!(
        r#"
name = "tetris-compaction"
seed = 41
[[particles]]
count = 600
diameter = 1.0
[[boundaries]]
type = "WalledBox"
width = 28.3
height = 40.0
[model]
type = "TetrisCompaction"
amplitude = 0.5
tap = 1
rest = 9
turn = 0.1
[run]
warmup = 0
measure = 100000
clog_time = inf
replicas = {replicas}
[[observers]]
type = "LatticeDensity"
region = [-14.0, 0.0, 14.0, 12.0]
every = 10
"#
    );
    let loaded = load(&text, &[]);
    let results: Vec<serde_json::Value> = (0..replicas)
        .map(|r| {
            let res = replica::run(
                &loaded,
                "p0000",
                r,
                run_seed(41, 0, r as u64),
                &mut |_| {},
                None,
            )
            .unwrap();
            res.observers["LatticeDensity"].clone()
        })
        .collect();
    let merged = loaded.scenario.observers[0].merge(&results).unwrap();
    let get = |k: &str| -> Vec<f64> {
        merged[k]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap_or(f64::NAN))
            .collect()
    };
    (get("time"), get("density"), get("density_stderr"))
}

#[test]
fn tapping_compacts_the_tetris_model_as_an_inverse_logarithm() {
    use discflow::observers::fit::least_squares;
    let (time, density, se) = compaction(6);
    // taps: one every 10 cycles; points thinned to log-spaced taps
    let mut picks: Vec<usize> = Vec::new();
    let mut next = 1.0f64;
    for (k, t) in time.iter().enumerate() {
        let taps = t / 10.0;
        if taps >= next {
            picks.push(k);
            next *= 1.25;
        }
    }
    let x: Vec<f64> = picks.iter().map(|&k| time[k] / 10.0).collect();
    let y: Vec<f64> = picks.iter().map(|&k| density[k]).collect();
    let s: Vec<f64> = picks.iter().map(|&k| se[k].max(1e-4)).collect();
    let (first, last) = (y[0], y[y.len() - 1]);
    let grown = (last - first) / (s[0].hypot(s[s.len() - 1]));
    assert!(grown > 5.0, "the lower part compacts: {first} -> {last}");
    // rho(t) = rho_inf - d / (1 + B ln(1 + t / tau)); with tau free the
    // four parameters trade off (for t >> tau only three combinations
    // count), so tau is one tap, the time of the first observation
    let tau = 1.0;
    let inverse_log = |t: f64, p: &[f64]| -> Option<(f64, Vec<f64>)> {
        let (r, d, b) = (p[0], p[1], p[2]);
        if b <= 0.0 {
            return None;
        }
        let l = (1.0 + t / tau).ln();
        let q = 1.0 + b * l;
        Some((r - d / q, vec![1.0, -1.0 / q, d * l / (q * q)]))
    };
    let fit = least_squares(
        &x,
        &y,
        &s,
        &[last + 0.02, last - first + 0.02, 0.5],
        &inverse_log,
    )
    .expect("the inverse logarithm fits");
    let (p, e) = (&fit.params, &fit.errors);
    eprintln!(
        "Tetris compaction, {} points: rho_inf = {:.4} ± {:.4}, drho = {:.4} ± {:.4}, B = {:.3} ± {:.3} (tau = 1 tap); chi2 = {:.1} for {} degrees of freedom",
        x.len(),
        p[0],
        e[0],
        p[1],
        e[1],
        p[2],
        e[2],
        fit.chi2,
        fit.dof
    );
    // a plain exponential approach does far worse over these decades
    let exponential = |t: f64, p: &[f64]| -> Option<(f64, Vec<f64>)> {
        let (r, d, tau) = (p[0], p[1], p[2]);
        if tau <= 0.0 {
            return None;
        }
        let e = (-t / tau).exp();
        Some((r - d * e, vec![1.0, -e, -d * e * t / (tau * tau)]))
    };
    let exp = least_squares(&x, &y, &s, &[last, last - first, 100.0], &exponential)
        .expect("an exponential fits");
    eprintln!(
        "exponential: chi2 = {:.1} for {} degrees of freedom",
        exp.chi2, exp.dof
    );
    assert!(
        fit.chi2 / fit.dof as f64 <= 3.0,
        "the inverse logarithm describes the curve (chi2 {} for {} dof)",
        fit.chi2,
        fit.dof
    );
    assert!(exp.chi2 > 3.0 * fit.chi2, "and an exponential does not");
    assert!(p[0] > last && p[2] > 0.0, "it still creeps up at the end");
}

#[test]
fn a_hop_from_outside_the_model_carries_the_sites_model_bits() {
    // the compaction model keeps each particle's orientation in its site's
    // model bits; Sites::hop (what a perturbation uses) moves them with the
    // particle and leaves the old site clear
    use discflow::core::sites::MODEL_BITS;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/snapshot/small-compaction.toml"
    ))
    .unwrap();
    let loaded = load(&text, &[]);
    let mut e = replica::engine(&loaded, 9).unwrap();
    e.advance(20).unwrap();
    let (particles, sites) = e.world.lattice_mut().unwrap();
    let set = sites.set().clone();
    let bits_of =
        |sites: &discflow::core::sites::Sites, s: Site| sites.state[set.slot(s)] & MODEL_BITS;
    // a particle lying along the marked diagonal, with a free neighbour
    let (i, to) = (0..particles.len())
        .filter(|&i| sites.site[i] != Site::NONE && bits_of(sites, sites.site[i]) != 0)
        .find_map(|i| {
            set.directions()
                .iter()
                .filter_map(|&d| set.neighbour(sites.site[i], d))
                .find(|&n| sites.is_free(n))
                .map(|n| (i, n))
        })
        .expect("a marked particle with a free neighbour");
    let (from, bits) = (sites.site[i], bits_of(sites, sites.site[i]));
    sites.hop(i, to);
    particles.position[i] = set.position(to);
    assert_eq!(sites.site[i], to);
    assert_eq!(bits_of(sites, to), bits);
    assert_eq!(sites.state[set.slot(from)] & (OCCUPIED | MODEL_BITS), 0);
    assert_ne!(sites.state[set.slot(to)] & OCCUPIED, 0);
    invariants::check(&e.world, expect(&e.world)).unwrap();
}

#[test]
fn a_shaken_void_model_follows_every_void_the_shaking_leaves() {
    // a full box drained by the void model releasing rarely, shaken near
    // its orifice whenever 5 steps pass without egress: the holes the
    // shaking leaves under particles must climb as voids do (the model
    // follows every void after a perturbation, Dynamics::world_changed),
    // not stay where they are with the particles above them stuck
    use discflow::core::engine::RunControl;
    use discflow::core::sites::Direction;
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/snapshot/small-void.toml"
    ))
    .unwrap();
    let loaded = load(
        &text,
        &[
            "particles.0.count=448",
            "model.release=0.05",
            "run.warmup=0",
            "run.measure=3000",
            "run.clog_time=inf",
            "unclog={after=5.0, perturbation={type=\"LatticeShake\", radius=6.0, cycles=5}}",
        ],
    );
    let mut e = replica::engine(&loaded, 21).unwrap();
    let out = e.run_with(&loaded.plan, RunControl::default()).unwrap();
    let unclogs = out
        .monitors
        .iter()
        .find(|(k, _)| k == "Unclog")
        .map(|(_, v)| v["unclogs"].as_u64().unwrap())
        .unwrap();
    assert!(unclogs > 50, "{unclogs}");
    // the holes under particles now, then after the rows' worth of steps
    // it takes a void to climb out (without shaking): only the voids
    // released since remain
    let holes_under_particles = |w: &World| {
        let sites = w.sites().unwrap();
        let set = sites.set();
        (0..set.rows())
            .flat_map(|r| set.columns(r).map(move |c| Site::new(r, c)))
            .filter(|&s| {
                sites.is_free(s)
                    && [Direction::UpLeft, Direction::UpRight]
                        .into_iter()
                        .filter_map(|d| set.neighbour(s, d))
                        .any(|n| sites.state[set.slot(n)] & OCCUPIED != 0)
            })
            .count()
    };
    let rows = e.world.sites().unwrap().set().rows() as u64;
    e.advance(2 * rows).unwrap();
    let left = holes_under_particles(&e.world);
    eprintln!("holes under particles after {unclogs} shakes: {left}");
    assert!(left <= 10, "{left} holes under particles");
}
