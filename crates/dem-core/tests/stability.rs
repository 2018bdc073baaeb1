//! Numerical stability at the extremes (SPEC section 8): overlaps near zero and
//! very large, coincident centres, stiffnesses from 1e3 to 1e13, radius ratio 1:100,
//! friction 0 and huge, a time step above critical, one, two and no particles.
//! (Coordinates offset by 1e6 m are in `impact.rs`, long-run drift in `energy.rs`.)

mod common;

use common::{R, dense_periodic, max_energy_error};
use dem_core::rng::Rng;
use dem_core::{
    Damping, DemError, Limits, Material, Partner, Periodic, Scene, Simulation, TimeStep, Wall,
};

fn two_disks(overlap: f64) -> Scene {
    let mut s = Scene::new(vec![[0.0, 0.0], [2.0 * R - overlap, 0.0]], vec![R, R]);
    s.material = Material {
        friction: 0.0,
        ..Material::default()
    };
    s.damping = Damping::none();
    s
}

fn separation_speed(overlap: f64) -> (f64, Simulation) {
    let mut sim = Simulation::new(two_disks(overlap)).unwrap();
    while sim.contacts().len() == 1 || sim.step_count() == 0 {
        sim.step().unwrap();
        assert!(sim.step_count() < 1_000_000, "the pair never separated");
    }
    sim.run(5).unwrap();
    let v = sim.velocities();
    (v[1][0] - v[0][0], sim)
}

#[test]
fn a_tiny_overlap_gives_the_eq2_force_of_its_rounded_geometry() {
    // 1e-15 r = 5e-18 m is a few ulps of the coordinates (ulp(0.005) = 8.7e-19 m):
    // the overlap itself is only known to rounding, so the check is that the force is
    // Eq. 2 of the overlap the engine measured, finite, and pushes the disks apart.
    let mut sim = Simulation::new(two_disks(1e-15 * R)).unwrap();
    sim.step().unwrap();
    let c = sim.contacts();
    assert_eq!(c.len(), 1);
    let m = Material::default();
    let delta = c[0].overlap;
    assert!(delta > 0.0 && delta < 1e-17, "{delta}");
    let expected = m.kn * delta * (delta * R / 2.0).sqrt();
    assert!((c[0].normal_force - expected).abs() <= 1e-12 * expected);
    let v = sim.velocities();
    assert!(v[1][0] - v[0][0] > 0.0 && v.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn a_half_radius_overlap_releases_its_elastic_energy() {
    let m = Material::default();
    let delta = 0.5 * R;
    let (v_rel, sim) = separation_speed(delta);
    assert!(sim.positions().iter().flatten().all(|x| x.is_finite()));
    // Elastic energy 2/5 K delta^(5/2) becomes kinetic energy m* v^2 / 2.
    let k = m.kn * (R / 2.0).sqrt();
    let e_el = 0.4 * k * delta.powf(2.5);
    let mstar = m.mass(R) / 2.0;
    let e_kin = 0.5 * mstar * v_rel * v_rel;
    // The release is a half-collision of about 10 steps at the default factor; the
    // impact test measures 2.6e-3 for a whole collision, hence 1 %.
    assert!(
        (e_kin - e_el).abs() < 1e-2 * e_el,
        "kinetic {e_kin:e} vs elastic {e_el:e}"
    );
}

#[test]
fn coincident_centres_are_rejected_by_name_or_pushed_apart_without_nan() {
    let scene = two_disks(2.0 * R);
    match Simulation::new(scene.clone()) {
        Err(DemError::ExcessiveOverlap {
            step: 0,
            particle: 0,
            partner: Partner::Particle(1),
            ratio,
            ..
        }) => assert_eq!(ratio, 2.0),
        other => panic!("expected an overlap error, got {other:?}"),
    }
    let mut scene = scene;
    scene.limits = Limits {
        max_overlap_ratio: 2.5,
        ..Limits::default()
    };
    let mut sim = Simulation::new(scene).unwrap();
    sim.run(200).unwrap();
    let x = sim.positions();
    assert!(x.iter().flatten().all(|v| v.is_finite()));
    assert!(x[1][0] - x[0][0] > 2.0 * R, "pushed apart along +x: {x:?}");
}

#[test]
fn stiffness_from_1e3_to_1e13_is_stable_with_the_automatic_step() {
    for kn in [1e3, 1e5, 1e7, 1e9, 1e11, 1e13] {
        let mut scene = dense_periodic(10, 10, 0.0099, 5e-5, 0.0, 3);
        scene.material.kn = kn;
        let err = max_energy_error(scene, 3000);
        assert!(err < 1e-3, "kn = {kn:e}: energy error {err:e}");
    }
}

#[test]
fn radius_ratio_1_to_100_conserves_energy() {
    // One disk of radius 0.1 m among 300 of 0.001 m, in a periodic box, agitated.
    let mut rng = Rng::new(9);
    let (big, small) = (0.1, 0.001);
    let side = 0.5;
    let mut pos = vec![[0.25, 0.25]];
    let mut radii = vec![big];
    while pos.len() < 301 {
        let p = [rng.range(0.0, side), rng.range(0.0, side)];
        let clear = pos.iter().zip(&radii).all(|(q, &r)| {
            let (dx, dy) = (p[0] - q[0], p[1] - q[1]);
            (dx * dx + dy * dy).sqrt() > r + small + 1e-4
        });
        if clear {
            pos.push(p);
            radii.push(small);
        }
    }
    let mut scene = Scene::new(pos, radii);
    scene.velocities = (0..301)
        .map(|k| {
            if k == 0 {
                [0.0, 0.0]
            } else {
                [rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)]
            }
        })
        .collect();
    scene.material.friction = 0.0;
    scene.damping = Damping::none();
    scene.periodic = Periodic {
        x: Some([0.0, side]),
        y: Some([0.0, side]),
    };
    let mut probe = Simulation::new(scene.clone()).unwrap();
    probe.run(5000).unwrap();
    let hits = probe.contacts().len();
    let err = max_energy_error(scene, 5000);
    eprintln!("1:100 radii: energy error {err:.2e}, {hits} contacts at the end");
    assert!(err < 1e-3, "{err}");
}

#[test]
fn friction_zero_and_huge_are_stable() {
    for mu in [0.0, 1e3] {
        let mut scene = dense_periodic(20, 20, 0.0099, 2e-4, 0.1, 4);
        scene.material = Material {
            friction: mu,
            ..Material::default()
        };
        scene.damping = Damping::none();
        let mut probe = Simulation::new(scene.clone()).unwrap();
        probe.run(3000).unwrap();
        let st = probe.stats();
        if mu > 1.0 {
            // Contacts slide only where the normal force vanishes (opening contacts).
            assert!((st.sliding as f64) < 0.01 * st.contacts as f64, "{st:?}");
        }
        // The agitated lattice integrates to 9.7e-4 without friction (energy.rs).
        let err = max_energy_error(scene, 3000);
        assert!(err < 2e-3, "mu = {mu}: balance error {err:e}");
    }
}

#[test]
fn fixed_step_above_critical_is_stopped_with_a_diagnostic() {
    let scene = dense_periodic(10, 10, 0.0099, 5e-5, 0.0, 3);
    let auto = Simulation::new(scene.clone()).unwrap().dt();
    let mut scene = scene;
    // The automatic step is 0.2 sqrt(m/k); the critical one is sqrt(2 m/k) = 7x it.
    scene.time_step = TimeStep::Fixed(10.0 * auto);
    match Simulation::new(scene) {
        Err(e @ DemError::TimeStepTooLarge { step: 0, .. }) => {
            let text = e.to_string();
            assert!(
                text.contains("step 0") && text.contains("particle"),
                "{text}"
            );
            let DemError::TimeStepTooLarge { dt, critical, .. } = e else {
                unreachable!()
            };
            assert!(dt > critical && critical > 5.0 * auto && critical < 10.0 * auto);
        }
        other => panic!("expected TimeStepTooLarge, got {other:?}"),
    }
}

#[test]
fn a_blow_up_stops_where_and_when_with_the_state_before_it() {
    // Two disks fly at each other with a fixed step that was fine while they were
    // apart: the first contact overlaps far beyond the limit.
    let mut scene = two_disks(-4e-3);
    scene.velocities = vec![[50.0, 0.0], [-50.0, 0.0]];
    scene.time_step = TimeStep::Fixed(1e-4);
    scene.neighbor.dt_check_interval = 1_000;
    let mut sim = Simulation::new(scene).unwrap();
    let mut before = (sim.positions(), sim.velocities(), sim.step_count());
    let err = loop {
        match sim.step() {
            Ok(()) => before = (sim.positions(), sim.velocities(), sim.step_count()),
            Err(e) => break e,
        }
        assert!(sim.step_count() < 100);
    };
    match &err {
        DemError::ExcessiveOverlap {
            step,
            particle: 0,
            partner: Partner::Particle(1),
            ratio,
            ..
        } => {
            assert_eq!(*step, before.2);
            assert!(*ratio > 1.0);
        }
        other => panic!("expected an overlap error, got {other:?}"),
    }
    assert_eq!(
        sim.positions(),
        before.0,
        "positions are those before the failing step"
    );
    assert_eq!(sim.velocities(), before.1);
    assert_eq!(
        sim.step().unwrap_err(),
        err,
        "a failed simulation stays failed"
    );
}

#[test]
fn energy_growth_without_input_is_detected() {
    // A fixed step 6.5 times the automatic one (factor 1.3, just under the critical
    // sqrt(2 m/k) of the initial overlaps): as the agitated lattice vibrates the
    // integration gains energy, by 5 % within about 750 steps.
    let scene = dense_periodic(10, 10, 0.0099, 2e-4, 0.5, 3);
    let probe = Simulation::new(scene.clone()).unwrap();
    let mut scene = scene;
    scene.time_step = TimeStep::Fixed(probe.dt() * 6.5);
    scene.neighbor.dt_check_interval = 1_000_000;
    common::track_energy(&mut scene, true);
    let mut sim = Simulation::new(scene).unwrap();
    let err = sim.run(20_000).unwrap_err();
    match err {
        DemError::EnergyGrowth {
            step,
            energy,
            initial,
            tolerance,
            ..
        } => {
            assert!(energy > initial * (1.0 + tolerance));
            assert_eq!(step + 1, sim.step_count());
        }
        other => panic!("expected EnergyGrowth, got {other}"),
    }
    assert!(sim.positions().iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn zero_one_and_two_particles() {
    let mut empty = Scene::default();
    empty.walls.push(Wall::new([0.0, 0.0], [0.0, 1.0]));
    let mut sim = Simulation::new(empty).unwrap();
    sim.run(10).unwrap();
    assert!(sim.is_empty() && sim.time() > 0.0 && sim.contacts().is_empty());

    // One particle under gravity: the scheme is exact for a constant force at the
    // sample points, x_k = x_0 + v_0 k dt + g (k dt)^2 / 2.
    let mut one = Scene::new(vec![[0.0, 1.0]], vec![R]);
    one.gravity = [0.0, -9.81];
    one.velocities = vec![[0.3, 0.0]];
    one.damping = Damping::none();
    let mut sim = Simulation::new(one).unwrap();
    let dt = sim.dt();
    sim.run(100).unwrap();
    let x = sim.positions()[0];
    let k = 100.0;
    assert!((x[0] - 0.3 * k * dt).abs() < 1e-12);
    assert!((x[1] - (1.0 - 9.81 * dt * dt * k * k / 2.0)).abs() < 1e-12);

    let (v_rel, _) = separation_speed(1e-4);
    assert!(v_rel > 0.0);
}
