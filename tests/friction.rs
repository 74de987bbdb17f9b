//! Frictional discs (Cundall–Strack with rotation) against answers known in
//! closed form: rolling and sliding down an incline, rolling resistance on a
//! floor, head-on and oblique collisions, energy in a stuck contact, and a
//! pile that keeps its slope where a frictionless one spreads flat.
//!
//! Units: discs of diameter 1 and mass 1, `eps = 1` (a pair spring of 1,
//! a wall spring of 2: the mirror image), so a contact lasts about 2.2 time
//! units and `dt = 0.01` resolves it two hundred times.

use std::sync::Arc;

use discflow::boundaries::{Lid, Wall};
use discflow::core::geometry::Path;
use discflow::core::{
    Boundary, DVec2, Dynamics, Events, FrictionLaw, Model, Particles, Recycler, Scene, World, rng,
};
use discflow::models::molecular_dynamics::rotation::{ANGLE, COLUMNS, OMEGA};
use discflow::models::molecular_dynamics::{MdDynamics, PARALLEL_FROM, Rotation};
use discflow::models::{CundallStrack, LinearSpringDashpot, MolecularDynamics};

fn law(mu: f64) -> CundallStrack {
    CundallStrack {
        mu,
        stiffness_ratio: 2.0 / 7.0,
        damping_ratio: 0.5,
        rolling: 0.0,
    }
}

fn model(dt: f64, gravity: f64, damping: f64, friction: CundallStrack) -> MolecularDynamics {
    MolecularDynamics {
        dt,
        gravity,
        contact: Box::new(LinearSpringDashpot {
            stiffness: 1.0,
            damping,
        }),
        friction: Some(Box::new(friction)),
        skin: 0.3,
        parallel_from: PARALLEL_FROM,
    }
}

/// The integrator itself (not through the engine), so that a test can read
/// the contact histories.
type Frictional = MdDynamics<LinearSpringDashpot, Rotation<CundallStrack>>;

fn integrator(m: &MolecularDynamics, friction: CundallStrack) -> Frictional {
    // the model's law, read back through its spring at d = 1 (eps / d²)
    let Some(spring) = m.contact.stiffness_and_damping(1.0) else {
        unreachable!("a linear spring-dashpot")
    };
    let contact = LinearSpringDashpot {
        stiffness: spring.stiffness,
        damping: spring.damping,
    };
    MdDynamics::turning(
        Box::new(contact),
        Rotation::new(Box::new(friction)),
        m,
        Recycler::closed(),
    )
}

/// Discs `(position, velocity, omega, diameter)` of unit density (mass
/// `d²`) among `walls`, with a lid far below and one far above that only
/// bound the grid.
fn world(discs: &[(DVec2, DVec2, f64, f64)], walls: Vec<Box<dyn Boundary>>) -> World {
    world_of(discs, walls, true)
}

/// [`world`], with the columns of rotating discs or without.
fn world_of(
    discs: &[(DVec2, DVec2, f64, f64)],
    mut walls: Vec<Box<dyn Boundary>>,
    rotating: bool,
) -> World {
    for height in [-60.0, 60.0] {
        walls.push(Box::new(Lid {
            height,
            width: 120.0,
            x: 0.0,
            damping: 1.0,
        }));
    }
    let scene = Scene::new(walls, 1.0, 1.0, 1.3).unwrap();
    let d: Vec<f64> = discs.iter().map(|x| x.3).collect();
    let m: Vec<f64> = d.iter().map(|d| d * d).collect();
    let columns = if rotating { &COLUMNS[..] } else { &[] };
    let particles = Particles::new(d, m, vec![0; discs.len()]).with_columns(columns);
    let mut w = World::new(Arc::new(scene), particles);
    for (i, (x, v, omega, _)) in discs.iter().enumerate() {
        w.activate(i, *x);
        w.particles_mut().velocity[i] = *v;
        if let Ok(column) = w.particles_mut().columns.real_mut(OMEGA) {
            column[i] = *omega;
        }
    }
    w
}

/// A straight wall from `a` to `b`.
fn segment(a: DVec2, b: DVec2) -> Box<dyn Boundary> {
    let path: Path =
        toml::from_str::<toml::Table>(&format!("path = [[{}, {}], [{}, {}]]", a.x, a.y, b.x, b.y))
            .unwrap()["path"]
            .clone()
            .try_into()
            .unwrap();
    Box::new(Wall {
        path,
        closed: false,
        damping: 1.0,
    })
}

struct Run {
    md: Frictional,
    world: World,
    rng: discflow::core::SimRng,
    events: Events,
}

impl Run {
    fn new(m: &MolecularDynamics, friction: CundallStrack, mut world: World) -> Run {
        let mut md = integrator(m, friction);
        let mut rng = rng::stream(1, 1);
        md.setup(&mut world, &mut rng).unwrap();
        Run {
            md,
            world,
            rng,
            events: Events::default(),
        }
    }

    fn step(&mut self) {
        self.md
            .step(&mut self.world, &mut self.rng, &mut self.events)
            .unwrap();
    }

    fn omega(&self, i: usize) -> f64 {
        self.world.particles().columns.real(OMEGA).unwrap()[i]
    }
}

/// Least-squares `s(t) = s0 + v0 t + a t² / 2`: returns `a`.
#[allow(clippy::needless_range_loop)] // a 3 × 3 elimination reads best indexed
fn fitted_acceleration(samples: &[(f64, f64)]) -> f64 {
    // normal equations of the basis (1, t, t²/2), in t shifted to the mean
    let n = samples.len() as f64;
    let tm = samples.iter().map(|s| s.0).sum::<f64>() / n;
    let basis = |t: f64| [1.0, t - tm, 0.5 * (t - tm) * (t - tm)];
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for &(t, s) in samples {
        let f = basis(t);
        for r in 0..3 {
            b[r] += f[r] * s;
            for c in 0..3 {
                a[r][c] += f[r] * f[c];
            }
        }
    }
    // Gaussian elimination, 3 × 3
    for k in 0..3 {
        for r in k + 1..3 {
            let q = a[r][k] / a[k][k];
            for c in k..3 {
                a[r][c] -= q * a[k][c];
            }
            b[r] -= q * b[k];
        }
    }
    let mut x = [0.0; 3];
    for k in (0..3).rev() {
        x[k] = (b[k] - (k + 1..3).map(|c| a[k][c] * x[c]).sum::<f64>()) / a[k][k];
    }
    x[2]
}

/// A disc released at rest on an incline of angle `theta` (a wall from
/// upper left to lower right), settled into it at the resting overlap:
/// the acceleration of its centre along the incline and its angular
/// acceleration, fitted over `t` in 20–120 time units.
fn down_the_incline(theta: f64, mu: f64) -> (f64, f64) {
    let g = 0.01;
    let along = DVec2::new(theta.cos(), -theta.sin());
    let up = DVec2::new(theta.sin(), theta.cos());
    let wall = segment(-40.0 * along, 40.0 * along);
    // wall spring 2 eps / d² = 2: resting overlap m g cos(theta) / 2
    let start = -30.0 * along + up * (0.5 - 0.5 * g * theta.cos());
    let m = model(0.01, g, 0.5, law(mu));
    let mut run = Run::new(
        &m,
        law(mu),
        world(&[(start, DVec2::ZERO, 0.0, 1.0)], vec![wall]),
    );
    let (mut s, mut w) = (Vec::new(), Vec::new());
    for step in 1..=12_000 {
        run.step();
        let t = step as f64 * 0.01;
        if t >= 20.0 {
            s.push((t, (run.world.position(0) - start).dot(along)));
            w.push((t, run.omega(0)));
        }
    }
    let alpha = (w[w.len() - 1].1 - w[0].1) / (w[w.len() - 1].0 - w[0].0);
    (fitted_acceleration(&s), alpha)
}

#[test]
fn a_disc_on_an_incline_below_the_friction_angle_rolls_at_two_thirds_g_sin_theta() {
    // tan(20°) = 0.36 <= 3 mu = 1.5: rolling without slipping
    let (theta, g) = (20f64.to_radians(), 0.01);
    let (a, alpha) = down_the_incline(theta, 0.5);
    let expected = 2.0 / 3.0 * g * theta.sin();
    // tolerance: the tangential spring's ringing, damped out by t = 20
    assert!(
        (a / expected - 1.0).abs() < 2e-3,
        "a = {a}, expected {expected}"
    );
    // rolling: the centre's acceleration is -r alpha (clockwise down the slope)
    assert!(
        (-0.5 * alpha / a - 1.0).abs() < 5e-3,
        "alpha = {alpha}, r alpha should be {a}"
    );
}

#[test]
fn a_disc_on_an_incline_beyond_the_friction_angle_slides_at_g_sin_minus_mu_cos() {
    // tan(60°) = 1.73 > 3 mu = 0.9: it slides, and the friction force
    // mu m g cos(theta) at the rim (r = 1/2, I = m d²/8 = 1/8) spins it up
    // clockwise at 4 mu g cos(theta)
    let (theta, g, mu) = (60f64.to_radians(), 0.01, 0.3);
    let (a, alpha) = down_the_incline(theta, mu);
    let expected = g * (theta.sin() - mu * theta.cos());
    assert!(
        (a / expected - 1.0).abs() < 2e-3,
        "a = {a}, expected {expected}"
    );
    let spin = -4.0 * mu * g * theta.cos();
    assert!(
        (alpha / spin - 1.0).abs() < 5e-3,
        "alpha = {alpha}, expected {spin}"
    );
}

#[test]
fn rolling_resistance_stops_a_rolling_disc_at_two_thirds_mu_r_g() {
    let (g, mu_r, v0) = (0.01, 0.02, 0.05);
    let floor = segment(DVec2::new(-50.0, 0.0), DVec2::new(50.0, 0.0));
    let friction = CundallStrack {
        rolling: mu_r,
        ..law(0.5)
    };
    let m = model(0.01, g, 0.5, friction);
    let start = DVec2::new(-20.0, 0.5 - 0.5 * g);
    // rolling without slipping to the right: omega = -v / r
    let disc = [(start, DVec2::new(v0, 0.0), -2.0 * v0, 1.0)];
    let mut run = Run::new(&m, friction, world(&disc, vec![floor]));
    let mut samples = Vec::new();
    let mut stopped = None;
    for step in 1..=60_000 {
        run.step();
        let t = step as f64 * 0.01;
        let v = run.world.particles().velocity[0].x;
        if (10.0..=25.0).contains(&t) {
            samples.push((t, run.world.position(0).x));
        }
        if stopped.is_none() && v <= 0.0 {
            stopped = Some(t);
        }
    }
    let a = fitted_acceleration(&samples);
    let expected = -2.0 / 3.0 * mu_r * g;
    assert!(
        (a / expected - 1.0).abs() < 5e-3,
        "a = {a}, expected {expected}"
    );
    let t = stopped.expect("the disc never stopped");
    assert!((t / (v0 / -expected) - 1.0).abs() < 0.02, "stopped at {t}");
    // and it stays put, held by the rolling spring
    let p = run.world.particles();
    assert!(p.velocity[0].length() < 1e-4 && run.omega(0).abs() < 2e-4);
}

/// Two unit discs meeting with relative normal speed `vn` and relative
/// tangential speed `vt` (no spin), until they part: the outgoing relative
/// normal and slip speeds over the incoming ones, the discs' spins, and the
/// linear and angular momentum (about the origin) before and after.
/// A stiff spring (`eps = 10⁶`, a contact of 0.0022 time units) keeps the
/// line of centres nearly fixed while they touch, as the closed forms
/// assume: it turns by `vt t_c / d`, which rotates the outgoing relative
/// velocity by as much (`4e-4` here, a change of `e_n` by `2 vt/vn` times
/// that).
fn collide(
    vn: f64,
    vt: f64,
    damping: f64,
    friction: CundallStrack,
) -> ((f64, f64), [f64; 2], [f64; 2]) {
    // touching at once, so that the line of centres is the x axis
    let discs = [
        (
            DVec2::new(-0.5 - 1e-7, 0.0),
            DVec2::new(0.5 * vn, 0.5 * vt),
            0.0,
            1.0,
        ),
        (
            DVec2::new(0.5 + 1e-7, 0.0),
            DVec2::new(-0.5 * vn, -0.5 * vt),
            0.0,
            1.0,
        ),
    ];
    let mut m = model(2e-5, 0.0, damping, friction);
    m.contact = Box::new(LinearSpringDashpot {
        stiffness: 1e6,
        damping,
    });
    let mut run = Run::new(&m, friction, world(&discs, Vec::new()));
    let angular = |run: &Run| -> f64 {
        let p = run.world.particles();
        (0..2)
            .map(|i| p.position[i].perp_dot(p.velocity[i]) + run.omega(i) / 8.0)
            .sum()
    };
    let l0 = angular(&run);
    let mut touched = false;
    for _ in 0..200_000 {
        run.step();
        let gap = run.world.position(1) - run.world.position(0);
        touched |= gap.length() < 1.0;
        if touched && gap.length() > 1.05 {
            break;
        }
        if touched && gap.length() < 1.0 {
            assert_eq!(
                run.md.spin().pair_contacts().len(),
                1,
                "the touching pair keeps a history"
            );
        }
    }
    assert!(
        run.md.spin().pair_contacts().is_empty(),
        "the history is dropped when the contact opens"
    );
    let p = run.world.particles();
    let dv = p.velocity[1] - p.velocity[0];
    // slip of 0 against 1 at the contact, normal n = -x̂ (from 1 to 0),
    // tangent t = perp(n) = -ŷ: (v0 - v1)·t - (r w0 + r w1)
    let slip = dv.y - 0.5 * (run.omega(0) + run.omega(1));
    let n = DVec2::X;
    let momentum = p.velocity[0] + p.velocity[1];
    (
        (dv.dot(n) / vn, slip / -vt),
        [run.omega(0), run.omega(1)],
        [momentum.length(), angular(&run) - l0],
    )
}

#[test]
fn a_head_on_collision_has_the_normal_restitution_of_the_spring_dashpot_and_no_spin() {
    let b = 100.0;
    let ((e_n, _), spin, [p, dl]) = collide(0.1, 0.0, b, law(0.5));
    // k = 10⁶, reduced mass 1/2
    let zeta = b / (2.0 * (1e6f64 * 0.5).sqrt());
    let expected = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
    assert!(
        (e_n / expected - 1.0).abs() < 0.01,
        "e_n = {e_n}, expected {expected}"
    );
    assert_eq!(spin, [0.0, 0.0], "a head-on collision exerts no torque");
    assert!(p < 1e-15 && dl.abs() < 1e-15);
}

#[test]
fn an_oblique_sliding_collision_loses_six_mu_vn_of_slip_and_conserves_momenta() {
    // Undamped, sliding throughout (2/7 vt > mu vn from the first step):
    // the tangential impulse is mu times the normal one, m vn, and each unit
    // of it changes the slip by 1/m_eff + 2 r²/I = 2 + 4 = 6.
    let (mu, vn, vt) = (0.1, 0.1, 0.2);
    let ((e_n, e_t), spin, [p, dl]) = collide(vn, vt, 0.0, law(mu));
    assert!((e_n - 1.0).abs() < 2e-3, "undamped: e_n = {e_n}");
    let expected = 1.0 - 6.0 * mu * vn / vt;
    assert!(
        (e_t / expected - 1.0).abs() < 5e-3,
        "e_t = {e_t}, expected {expected}"
    );
    // equal torques r mu J_n on both discs, I = 1/8: omega = 4 mu vn... signs alike
    assert!((spin[0] - spin[1]).abs() < 1e-12, "spins {spin:?}");
    assert!(
        (spin[0].abs() / (4.0 * mu * vn) - 1.0).abs() < 5e-3,
        "spins {spin:?}"
    );
    assert!(p < 1e-14, "momentum {p}");
    // The torques act with lever arm r (SPEC, and LAMMPS), not r - delta/2,
    // so angular momentum about the origin changes by about -delta J_t:
    // at most the largest overlap vn / omega_n times mu m vn.
    let bound = vn / (2e6f64).sqrt() * mu * vn;
    assert!(
        dl.abs() < bound,
        "angular momentum changed by {dl}, more than {bound}"
    );
}

/// The energy of the world with the normal and tangential springs of its
/// touching pairs (no boundary contacts in these tests).
fn energy(run: &Run) -> f64 {
    let p = run.world.particles();
    let omega = p.columns.real(OMEGA).unwrap();
    let kinetic: f64 = (0..p.len())
        .map(|i| {
            let inertia = p.mass[i] * p.diameter[i] * p.diameter[i] / 8.0;
            0.5 * p.mass[i] * p.velocity[i].length_squared() + 0.5 * inertia * omega[i] * omega[i]
        })
        .sum();
    let springs: f64 = run
        .md
        .spin()
        .pair_contacts()
        .iter()
        .map(|c| {
            let (i, j) = (c.i as usize, c.j as usize);
            let d = 0.5 * (p.diameter[i] + p.diameter[j]);
            let delta = (d - (p.position[i] - p.position[j]).length()).max(0.0);
            let k = 1.0 / (d * d);
            0.5 * k * delta * delta + 0.5 * (2.0 / 7.0) * k * c.history[0] * c.history[0]
        })
        .sum();
    kinetic + springs
}

#[test]
fn energy_is_conserved_in_a_stuck_contact_without_damping() {
    // mu so large that the contact sticks while it is open by more than
    // 1e-9: the springs store and return energy; only velocity Verlet's
    // O(dt²) error remains
    let friction = CundallStrack {
        damping_ratio: 0.0,
        ..law(1e6)
    };
    let discs = [
        (DVec2::new(-0.55, 0.0), DVec2::new(0.05, 0.1), 0.3, 1.0),
        (DVec2::new(0.55, 0.0), DVec2::new(-0.05, -0.02), -0.1, 1.0),
    ];
    let m = model(1e-3, 0.0, 0.0, friction);
    let mut run = Run::new(&m, friction, world(&discs, Vec::new()));
    let e0 = energy(&run);
    let (mut worst, mut stuck_steps) = (0.0f64, 0);
    for _ in 0..40_000 {
        run.step();
        if !run.md.spin().pair_contacts().is_empty() {
            stuck_steps += 1;
            worst = worst.max((energy(&run) / e0 - 1.0).abs());
        } else if stuck_steps > 0 {
            break;
        }
    }
    assert!(
        stuck_steps > 1000,
        "in contact for {stuck_steps} steps only"
    );
    assert!(worst < 1e-5, "energy drifted by {worst} of itself");
}

#[test]
fn frictionless_spinning_discs_keep_their_spin_and_conserve_energy() {
    let discs: Vec<_> = (0..4)
        .map(|k| {
            let k = k as f64;
            (
                DVec2::new(-3.0 + 2.0 * k, 0.1 * k),
                DVec2::new(0.05 * (1.0 - k), 0.01 * k),
                0.2 * k - 0.3,
                1.0,
            )
        })
        .collect();
    let m = model(1e-3, 0.0, 0.0, law(0.0));
    let mut run = Run::new(&m, law(0.0), world(&discs, Vec::new()));
    let e0 = energy(&run);
    for _ in 0..100_000 {
        run.step();
    }
    assert!((energy(&run) / e0 - 1.0).abs() < 1e-6);
    for (i, d) in discs.iter().enumerate() {
        assert_eq!(run.omega(i), d.2, "mu = 0 exerts no torque");
    }
    let angle = run.world.particles().columns.real(ANGLE).unwrap()[3];
    assert!(
        (angle - 0.3 * 100.0).abs() < 1e-9,
        "the angle is omega t: {angle}"
    );
}

/// A heap of 210 discs (diameters 1 and 0.9, in a triangle of 20 rows,
/// 60°) on a rough floor (teeth 1 wide and 0.3 deep: on a flat floor the
/// bottom discs of a frictional heap roll away, there being no rolling
/// resistance) between far walls, left to settle for `time`: the heap's
/// height over the half-width of the middle 90% of its discs, as an angle
/// in degrees, and the discs' positions.
fn heap(friction: Option<CundallStrack>, time: f64) -> (f64, Vec<DVec2>) {
    let g = 0.01;
    let mut teeth = String::from("path = [[-58.0, 40.0]");
    for k in -58..58 {
        teeth.push_str(&format!(", [{}, 0.0], [{}, 0.3]", k as f64, k as f64 + 0.5));
    }
    teeth.push_str(", [58.0, 0.0], [58.0, 40.0]]");
    let path: Path = toml::from_str::<toml::Table>(&teeth).unwrap()["path"]
        .clone()
        .try_into()
        .unwrap();
    let floor: Vec<Box<dyn Boundary>> = vec![Box::new(Wall {
        path,
        closed: false,
        damping: 1.0,
    })];
    let mut discs = Vec::new();
    for row in 0..20 {
        for k in 0..20 - row {
            let x = -9.5 + row as f64 * 0.5 + k as f64;
            let d = if (row + k) % 2 == 0 { 1.0 } else { 0.9 };
            discs.push((
                DVec2::new(x * 1.02, 0.9 + row as f64 * 0.9),
                DVec2::ZERO,
                0.0,
                d,
            ));
        }
    }
    let mut m = model(0.02, g, 0.5, law(0.5));
    m.friction = friction.map(|f| Box::new(f) as Box<dyn FrictionLaw>);
    let w = world_of(&discs, floor, friction.is_some());
    let dynamics = m.build(&w, Recycler::closed()).unwrap();
    let mut e = discflow::core::engine::Engine::new(w, dynamics, rng::stream(3, 1), Vec::new());
    e.advance((time / 0.02) as u64).unwrap();
    let p = e.world.particles();
    let top = p.position.iter().map(|x| x.y).fold(0.0, f64::max);
    let mut xs: Vec<f64> = p.position.iter().map(|x| x.x).collect();
    xs.sort_by(f64::total_cmp);
    let (lo, hi) = (xs[10], xs[199]);
    let angle = ((top - 0.8) / (0.5 * (hi - lo))).atan().to_degrees();
    (angle, p.position.clone())
}

#[test]
fn a_frictional_heap_keeps_its_slope_where_a_frictionless_one_spreads_flatter() {
    let (frictional, early) = heap(Some(law(0.5)), 600.0);
    let (_, late) = heap(Some(law(0.5)), 1500.0);
    let (frictionless, _) = heap(None, 1500.0);
    let moved = early
        .iter()
        .zip(&late)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max);
    assert!(
        moved < 1e-3,
        "a disc moved by {moved} between t = 600 and 1500"
    );
    // measured: 16.4° and 8.1° (a frictionless heap on a rough floor
    // keeps a little slope: its bottom discs are locked by the teeth)
    assert!(
        frictional > 12.0,
        "the frictional heap stands at {frictional:.1}°"
    );
    assert!(
        frictionless < 0.6 * frictional,
        "the frictionless heap stands at {frictionless:.1}°, the frictional one at {frictional:.1}°"
    );
}
