//! Molecular dynamics (SPEC §3) against analytic answers: conservation in
//! elastic collisions, the restitution coefficient of the linear
//! spring-dashpot, the resting overlap under gravity, the Verlet list against
//! a brute-force pair loop, conservation of N, and the blow-up error.

use std::sync::Arc;

use discflow::boundaries::Lid;
use discflow::core::engine::Engine;
use discflow::core::{
    Boundary, ContactLaw, DVec2, Dynamics, Event, Events, Model, ParticleState, Particles,
    Recycler, Scene, World, registry, rng,
};
use discflow::models::molecular_dynamics::{
    MdDynamics, PARALLEL_FROM, brute_force_accelerations, list_accelerations,
};
use discflow::models::{LinearSpringDashpot, MolecularDynamics};
use discflow::scenarios::{self, replica};

fn model(dt: f64, gravity: f64, damping: f64) -> MolecularDynamics {
    MolecularDynamics {
        dt,
        gravity,
        contact: Box::new(LinearSpringDashpot {
            stiffness: 1.0,
            damping,
        }),
        friction: None,
        skin: 0.3,
        parallel_from: PARALLEL_FROM,
    }
}

/// Free discs: a far-away floor only bounds the grid.
fn free_world(discs: &[(DVec2, DVec2, f64)], floor: f64) -> World {
    let lid: Box<dyn Boundary> = Box::new(Lid {
        height: floor,
        width: 40.0,
        x: 0.0,
        damping: 1.0,
    });
    let scene = Scene::new(vec![lid], 1.0, 1.0, 1.3).unwrap();
    let d: Vec<f64> = discs.iter().map(|x| x.2).collect();
    let m: Vec<f64> = d.iter().map(|d| d * d).collect();
    let mut w = World::new(Arc::new(scene), Particles::new(d, m, vec![0; discs.len()]));
    for (i, (p, v, _)) in discs.iter().enumerate() {
        w.activate(i, *p);
        w.particles_mut().velocity[i] = *v;
    }
    w
}

fn engine(world: World, m: &MolecularDynamics) -> Engine {
    let dynamics = m.build(&world, Recycler::closed()).unwrap();
    Engine::new(world, dynamics, rng::stream(1, 1), Vec::new())
}

fn energy(w: &World) -> f64 {
    let p = w.particles();
    (0..p.len())
        .map(|i| 0.5 * p.mass[i] * p.velocity[i].length_squared())
        .sum()
}

fn momentum(w: &World) -> DVec2 {
    let p = w.particles();
    (0..p.len()).map(|i| p.velocity[i] * p.mass[i]).sum()
}

#[test]
fn elastic_head_on_collision_conserves_energy_and_momentum() {
    let discs = [
        (DVec2::new(-1.0, 0.0), DVec2::new(0.1, 0.0), 1.0),
        (DVec2::new(1.0, 0.0), DVec2::new(-0.05, 0.0), 1.4),
    ];
    let mut e = engine(free_world(&discs, -30.0), &model(1e-3, 0.0, 0.0));
    let (e0, p0) = (energy(&e.world), momentum(&e.world));
    e.advance(40_000).unwrap();
    let p = e.world.particles();
    assert!(
        p.position[1].x - p.position[0].x > 1.3,
        "the discs never separated"
    );
    // tolerance: velocity Verlet's energy error after the contact, O(dt²)
    assert!(
        (energy(&e.world) / e0 - 1.0).abs() < 1e-6,
        "energy {} -> {}",
        e0,
        energy(&e.world)
    );
    assert!(
        (momentum(&e.world) - p0).length() < 1e-12,
        "momentum {p0} -> {}",
        momentum(&e.world)
    );
    // elastic 1D collision of masses 1 and 1.96: the textbook outgoing speeds
    let (m1, m2, u1, u2) = (1.0, 1.96, 0.1, -0.05);
    let v1 = ((m1 - m2) * u1 + 2.0 * m2 * u2) / (m1 + m2);
    assert!(
        (p.velocity[0].x - v1).abs() < 1e-6,
        "v1 {} vs {v1}",
        p.velocity[0].x
    );
}

#[test]
fn restitution_matches_the_linear_spring_dashpot() {
    for b in [0.05, 0.1, 0.3] {
        let discs = [
            (DVec2::new(-0.6, 0.0), DVec2::new(0.05, 0.0), 1.0),
            (DVec2::new(0.6, 0.0), DVec2::new(-0.05, 0.0), 1.0),
        ];
        let mut e = engine(free_world(&discs, -30.0), &model(1e-4, 0.0, b));
        e.advance(200_000).unwrap();
        let p = e.world.particles();
        let after = (p.velocity[1].x - p.velocity[0].x) / 0.1;
        // k = eps / d² = 1, reduced mass 1/2: zeta = b / (2 sqrt(k mu))
        let zeta = b / (2.0 * 0.5f64.sqrt());
        let expected = (-std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt()).exp();
        assert!(
            (after / expected - 1.0).abs() < 0.01,
            "b = {b}: e = {after}, expected {expected}"
        );
    }
}

#[test]
fn a_disc_resting_on_a_wall_settles_at_the_analytic_overlap() {
    // floor at y = 0; disc of diameter 1, mass 1, g = 1e-4: overlap m g d² / (2 eps) = 5e-5
    let discs = [(DVec2::new(0.0, 0.5), DVec2::ZERO, 1.0)];
    let mut e = engine(free_world(&discs, 0.0), &model(1e-2, 1e-4, 0.5));
    e.advance(200_000).unwrap();
    let p = e.world.particles();
    let overlap = 0.5 - p.position[0].y;
    assert!((overlap / 5e-5 - 1.0).abs() < 1e-3, "overlap {overlap}");
    assert!(p.velocity[0].length() < 1e-9);
}

#[test]
fn md_hopper_long_run_conserves_n_and_its_forces_match_a_brute_force_loop() {
    // The paper's MD hopper at dt = 0.01 for 1500 time units: the lattice
    // collapses into a pile and discs recirculate through ShiftUp.
    let text = include_str!("../scenarios/paper/figA-md-mono-round.toml");
    let faster = scenarios::Override::parse("model.dt=0.01").unwrap();
    let loaded = scenarios::load_text("md.toml", text, &[faster]).unwrap();
    let mut e = replica::engine(&loaded, 8).unwrap();
    let egress = egress_over(&mut e, 150_000);
    let p = e.world.particles();
    assert!(egress > 50, "{egress} egress");
    assert_eq!(p.len(), 2048);
    assert_eq!(
        p.state
            .iter()
            .filter(|s| **s == ParticleState::Active)
            .count(),
        2048
    );
    assert!(p.position.iter().chain(&p.velocity).all(|v| v.is_finite()));
    // every disc between the walls (or above the top, between the guard walls)
    for x in &p.position {
        assert!(x.x.abs() < 41.5 && x.y > -1.0, "escaped to {x}");
    }

    let touching = forces_match_brute_force(&loaded, &e.world);
    assert!(
        touching > 1000,
        "only {touching} discs in contact: the test proves little"
    );
}

#[test]
fn the_verlet_list_updated_in_place_holds_every_touching_pair_at_every_step() {
    // The paper's MD hopper at dt = 0.01: discs recirculate through
    // ShiftUp, and the list moves the references of the few that went half
    // a skin (or came back in) instead of being built again. Its forces must
    // be a brute-force loop's, sampled along the run, and the in-place
    // updates must outnumber the builds.
    let text = include_str!("../scenarios/paper/figA-md-mono-round.toml");
    let faster = scenarios::Override::parse("model.dt=0.01").unwrap();
    let loaded = scenarios::load_text("md.toml", text, &[faster]).unwrap();
    let md: MolecularDynamics = registry::rebuild(&*loaded.scenario.model).unwrap();
    let mut world = replica::initial_world(&loaded, 8).unwrap();
    let mut dynamics =
        MdDynamics::<dyn ContactLaw>::new(md.contact.clone(), &md, loaded.recycler.clone());
    let mut rng = rng::stream(8, 1);
    let mut events = Events::default();
    dynamics.setup(&mut world, &mut rng).unwrap();
    let (mut checked, mut touching) = (0, 0);
    for step in 1..=100_000 {
        events.clear();
        dynamics.step(&mut world, &mut rng, &mut events).unwrap();
        if step > 50_000 && step % 250 == 0 {
            let own = dynamics.accelerations_from_its_list(&world);
            let brute = brute_force_accelerations(&world, md.contact.as_ref(), md.gravity);
            for (i, (a, b)) in own.iter().zip(&brute).enumerate() {
                assert!(
                    (*a - *b).length() < 1e-12,
                    "step {step}, particle {i}: {a} vs {b}"
                );
                touching += ((*b - DVec2::new(0.0, -md.gravity)).length() > 1e-9) as usize;
            }
            checked += 1;
        }
    }
    let list = dynamics.neighbors();
    assert_eq!(checked, 200);
    assert!(
        touching > 200 * 1000,
        "{touching} touching discs in all: the test proves little"
    );
    assert!(
        list.updates() > 10 * list.builds(),
        "{} updates, {} builds: the list was built, not updated",
        list.updates(),
        list.builds()
    );
}

/// Egress events over `steps` steps.
fn egress_over(e: &mut Engine, steps: u64) -> usize {
    let mut egress = 0;
    for _ in 0..steps {
        egress += e
            .step_once()
            .unwrap()
            .iter()
            .filter(|x| matches!(x, Event::Egress { .. }))
            .count();
    }
    egress
}

/// The Verlet list and the cell lists give the forces of a brute-force
/// loop over every pair and every wall piece; returns how many discs touch
/// something.
fn forces_match_brute_force(loaded: &scenarios::LoadedScenario, w: &World) -> usize {
    let md: MolecularDynamics = registry::rebuild(&*loaded.scenario.model).unwrap();
    let mut world = w.clone();
    let fast = list_accelerations(&mut world, &md);
    let brute = brute_force_accelerations(&world, md.contact.as_ref(), md.gravity);
    let mut touching = 0;
    for (i, (a, b)) in fast.iter().zip(&brute).enumerate() {
        assert!((*a - *b).length() < 1e-12, "particle {i}: {a} vs {b}");
        touching += ((*b - DVec2::new(0.0, -md.gravity)).length() > 1e-9) as usize;
    }
    touching
}

#[test]
fn a_blow_up_stops_with_an_error_naming_dt() {
    let discs = [
        (DVec2::new(-0.45, 0.0), DVec2::ZERO, 1.0),
        (DVec2::new(0.45, 0.0), DVec2::ZERO, 1.0),
    ];
    let stiff = MolecularDynamics {
        dt: 2.0,
        gravity: 0.0,
        contact: Box::new(LinearSpringDashpot {
            stiffness: 100.0,
            damping: 0.0,
        }),
        friction: None,
        skin: 0.3,
        parallel_from: PARALLEL_FROM,
    };
    let mut e = engine(free_world(&discs, -30.0), &stiff);
    let err = e.advance(100).unwrap_err().to_string();
    assert!(
        err.contains("the simulation blew up") && err.contains("dt = 2 is too large"),
        "{err}"
    );
}

#[test]
fn md_in_a_funnel_with_curved_shoulders_conserves_n_and_its_wall_forces_match() {
    // The funnel example with soft discs: walls of segments and arcs, guard
    // walls above the top, stronger gravity so that it drains quickly.
    let text = include_str!("../scenarios/examples/funnel-neck.toml");
    let sets = [
        "model={type=\"MolecularDynamics\", dt=0.01, gravity=1e-3, contact={type=\"LinearSpringDashpot\", damping=0.5}}",
        "boundaries.0.guard=inf",
    ];
    let overrides: Vec<scenarios::Override> = sets
        .iter()
        .map(|s| scenarios::Override::parse(s).unwrap())
        .collect();
    let loaded =
        scenarios::load_text("funnel.toml", text, &overrides).unwrap_or_else(|e| panic!("{e}"));
    let mut e = replica::engine(&loaded, 3).unwrap();
    let egress = egress_over(&mut e, 30_000);
    let p = e.world.particles();
    assert!(egress > 20, "{egress} egress");
    assert_eq!(p.active_count(), 300);
    for x in &p.position {
        assert!(x.x.abs() < 20.5 && x.y > -1.0, "escaped to {x}");
    }
    assert!(forces_match_brute_force(&loaded, &e.world) > 100);
}

#[test]
fn the_largest_stable_step_is_refused_and_the_one_below_it_holds() {
    // a disc resting on a floor (the mirror law: spring 2 eps/d², mass 1)
    // oscillates about its rest height at ω = √2; velocity Verlet holds the
    // oscillation bounded while ω dt < 2 and makes it grow beyond. The
    // loader's check refuses dt from 2/ω = √2 up, for this disc
    let limit = 2.0 / 2f64.sqrt();
    let kinds = [(1.0, 1.0)];
    assert!(
        model(0.99 * limit, 0.1, 0.0)
            .validate_for_particles(&kinds)
            .is_ok()
    );
    let err = model(1.01 * limit, 0.1, 0.0)
        .validate_for_particles(&kinds)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("velocity Verlet is unstable from dt = 1.4142"),
        "{err}"
    );
    // rest overlap g m / k = 0.05 below the floor's reach, pushed 0.01
    // further in
    let floor = -10.0;
    let rest = floor + 0.5 - 0.05;
    let run = |dt: f64| {
        let discs = [(DVec2::new(0.0, rest - 0.01), DVec2::ZERO, 1.0)];
        let mut e = engine(free_world(&discs, floor), &model(dt, 0.1, 0.0));
        let mut worst: f64 = 0.0;
        for _ in 0..400 {
            if e.advance(1).is_err() {
                return f64::INFINITY;
            }
            worst = worst.max((e.world.particles().position[0].y - rest).abs());
        }
        worst
    };
    let below = run(0.95 * limit);
    assert!(
        below < 0.05,
        "below the limit the oscillation grew to {below}"
    );
    let above = run(1.05 * limit);
    assert!(above > 1.0, "above the limit it stayed within {above}");
}
