//! The contact sub-models beside Hertz, checked against physics: the linear
//! spring–dashpot against its closed-form impact, its energy against the scheme's
//! conservation for linear springs, rolling resistance against the stopping distance
//! its torque limit gives a rolling disk; and against the engine's own guarantees:
//! the same bits for any thread count and for the scalar and lane kernels, a resumed
//! state continuing bit for bit, parameters of another model refused.

mod common;

use common::dense_periodic;
use dem_core::{
    ContactConvention, ContactModel, Damping, DemError, Material, Physics, RollingResistance,
    Scene, Simulation, TimeStep, Wall,
};

const R: f64 = 0.005;

/// The linear model with `kn` (N/m), no friction.
fn linear(kn: f64) -> Material {
    Material {
        model: ContactModel::Linear,
        kn,
        ks: 0.0,
        friction: 0.0,
        ..Material::default()
    }
}

/// Two equal disks meeting head on at 1 m/s under the linear model with normal
/// damping ratio `beta`, at the automatic step of `factor`. Returns the contact
/// duration (zero crossings of the overlap, linearly interpolated) and the
/// restitution (separation over approach speed, after the contact).
fn linear_impact(beta: f64, factor: f64) -> (f64, f64, f64) {
    let gap = 0.04 * R;
    let mut scene = Scene::new(
        vec![[-R - gap / 2.0, 0.0], [R + gap / 2.0, 0.0]],
        vec![R, R],
    );
    scene.velocities = vec![[0.5, 0.0], [-0.5, 0.0]];
    scene.material = linear(1e6);
    scene.damping = Damping {
        local: 0.0,
        normal_ratio: beta,
        ..Damping::default()
    };
    scene.time_step = TimeStep::auto(factor);
    let m = scene.material.mass(R);
    let omega = (1e6 / (m / 2.0)).sqrt();
    let mut sim = Simulation::new(scene).unwrap();
    let overlap = |s: &Simulation| {
        let x = s.positions();
        2.0 * R - (x[1][0] - x[0][0])
    };
    let (mut prev, mut t_prev) = (overlap(&sim), sim.time());
    let (mut start, mut end) = (None, None);
    for _ in 0..200_000 {
        sim.step().unwrap();
        let (d, t) = (overlap(&sim), sim.time());
        let crossing = t_prev + (t - t_prev) * prev / (prev - d);
        if prev <= 0.0 && d > 0.0 {
            start = Some(crossing);
        }
        if prev > 0.0 && d <= 0.0 {
            end = Some(crossing);
            break;
        }
        (prev, t_prev) = (d, t);
    }
    // A few steps apart: the disks now move freely.
    for _ in 0..10 {
        sim.step().unwrap();
    }
    let v = sim.velocities();
    let e = (v[1][0] - v[0][0]) / 1.0;
    (end.unwrap() - start.unwrap(), e, omega)
}

/// The linear spring–dashpot's closed form: a contact of `m*` lasts
/// `pi / (omega sqrt(1 - beta^2))` and leaves at `exp(-pi beta / sqrt(1 - beta^2))` of
/// its approach speed, `omega = sqrt(kn / m*)`. Undamped, central difference keeps
/// both to second order in the step (measured 3e-5 and 2e-5 at a step factor of
/// 0.02, about 110 steps per contact; bound 1e-4). The dashpot reads the half-step
/// velocity, and the contact starts between two steps where the dashpot's force
/// jumps to `c v0`, so the damped figures are first order in `omega dt`: the duration
/// with a steady coefficient (measured 0.097 `omega dt` at beta 0.2, 0.170 at 0.5;
/// bound 0.4), the restitution with one that depends on where in a step the contact
/// starts (measured 0.01 to 1.19 `omega dt`; bound 2).
#[test]
fn linear_impact_matches_the_spring_dashpot_solution() {
    for beta in [0.0, 0.2, 0.5] {
        let root = (1.0f64 - beta * beta).sqrt();
        for factor in [0.04, 0.02, 0.01, 0.005] {
            let (tc, e, omega) = linear_impact(beta, factor);
            let tc_exact = std::f64::consts::PI / (omega * root);
            let e_exact = (-std::f64::consts::PI * beta / root).exp();
            let (et, ee) = ((tc / tc_exact - 1.0).abs(), (e / e_exact - 1.0).abs());
            // The step is factor sqrt(m / kn) with m = 2 m*: omega dt = factor sqrt(2).
            let omega_dt = factor * std::f64::consts::SQRT_2;
            eprintln!(
                "beta {beta} factor {factor}: omega dt {omega_dt:.3e}, duration error \
                 {et:.2e} ({:.3} omega dt), restitution error {ee:.2e} ({:.3} omega dt)",
                et / omega_dt,
                ee / omega_dt
            );
            if beta == 0.0 {
                if factor <= 0.02 {
                    assert!(et < 1e-4 && ee < 1e-4, "factor {factor}: {et} {ee}");
                }
            } else {
                assert!(
                    et < 0.4 * omega_dt && ee < 2.0 * omega_dt,
                    "beta {beta}: {et} {ee}"
                );
            }
        }
    }
}

/// A disordered box under the undamped linear model, frictionless and frictional,
/// with energy tracking: the total energy stays at its initial value. Central
/// difference conserves the discrete energy of linear springs exactly while the
/// contacts persist; each contact that opens or closes between two steps leaves an
/// error, so the drift converges with the step, at second order: measured 7.7e-4 and
/// 7.0e-4 (frictionless, frictional) at the default factor 0.2, 0.31 and 0.29 of that
/// at 0.1. Bounds: 1.5e-3, and 0.4 of it at the half step.
#[test]
fn linear_model_conserves_energy() {
    for friction in [0.0, 0.4] {
        let worst_at = |factor: f64| {
            let mut scene = dense_periodic(12, 12, 0.0099, 2e-4, 0.3, 5);
            scene.material = Material {
                model: ContactModel::Linear,
                kn: 2e6,
                ks: 1e6,
                friction,
                ..Material::default()
            };
            scene.time_step = TimeStep::auto(factor);
            common::track_energy(&mut scene, true);
            let mut sim = Simulation::new(scene).unwrap();
            sim.step().unwrap();
            let e0 = sim.energy().unwrap().total();
            let mut worst = 0.0f64;
            // The same simulated time at either step.
            let steps = (800.0 / factor) as usize;
            for _ in 0..steps {
                sim.step().unwrap();
                worst = worst.max((sim.energy().unwrap().total() / e0 - 1.0).abs());
            }
            let e = sim.energy().unwrap();
            assert!(sim.stats().contacts > 100);
            if friction > 0.0 {
                assert!(e.dissipated_friction > 0.0, "contacts slid");
            }
            worst
        };
        let (coarse, fine) = (worst_at(0.2), worst_at(0.1));
        eprintln!(
            "friction {friction}: worst relative energy error {coarse:.2e} at 0.2, {fine:.2e} at 0.1"
        );
        assert!(
            coarse < 1.5e-3 && fine < 0.4 * coarse,
            "friction {friction}: {coarse} {fine}"
        );
    }
}

/// A disk rolling on a frictional floor under gravity, started in rolling contact at
/// 0.1 m/s. Rolling resistance caps the resisting torque at `mu_r R* m g`; rolling
/// without slip the disk (kinetic energy `3/4 m v^2`) then decelerates at
/// `2 mu_r g / 3` and stops after `3 v0^2 / (4 mu_r g)`. Measured within 0.02 % of it
/// (the spring stage at the start and at rest, and the Hertz floor's compliance); the
/// tolerance is 0.2 %. Without rolling resistance the same disk keeps rolling.
#[test]
fn rolling_resistance_stops_a_rolling_disk_where_its_limit_says() {
    let (v0, mu_r, g) = (0.1, 0.1, 9.81);
    let run = |rolling: Option<RollingResistance>, track: bool| {
        let m = Material::default().mass(R);
        // Start at the floor's equilibrium overlap under m g (Hertz, R* = r).
        let kk = Material::default().kn * R.sqrt();
        let delta = (m * g / kk).powf(2.0 / 3.0);
        let mut scene = Scene::new(vec![[0.0, R - delta]], vec![R]);
        scene.velocities = vec![[v0, 0.0]];
        scene.spins = vec![-v0 / R];
        scene.gravity = [0.0, -g];
        scene.walls = vec![Wall::new([0.0, 0.0], [0.0, 1.0])];
        scene.material = Material {
            wall_friction: 0.5,
            rolling,
            ..Material::default()
        };
        scene.damping = Damping::none();
        let mut physics = scene.physics();
        physics.friction = true;
        physics.track_energy = track;
        scene.physics = Some(physics);
        let mut sim = Simulation::new(scene).unwrap();
        let t_stop = v0 / (2.0 * mu_r * g / 3.0);
        let mut stopped_at = None;
        while sim.time() < 1.5 * t_stop {
            sim.step().unwrap();
            if stopped_at.is_none() && sim.velocities()[0][0] <= 0.0 {
                stopped_at = Some(sim.positions()[0][0]);
            }
        }
        (sim, stopped_at)
    };
    let rolling = RollingResistance {
        stiffness: 1e5,
        damping: 50.0,
        friction: mu_r,
    };
    let (sim, stopped_at) = run(Some(rolling), false);
    let expected = 3.0 * v0 * v0 / (4.0 * mu_r * g);
    let x = stopped_at.expect("the disk stops");
    eprintln!("stopped after {x:.6e} m against {expected:.6e} m");
    assert!((x / expected - 1.0).abs() < 2e-3, "{x} vs {expected}");
    // At rest it stays there: the rolling spring holds it.
    let v = sim.velocities()[0];
    assert!(
        v[0].abs() < 1e-4 && sim.spins()[0].abs() < 1e-4 / R,
        "{v:?}"
    );
    let (free, stopped) = run(None, false);
    assert!(stopped.is_none() && free.velocities()[0][0] > 0.99 * v0);
    // The energy balance closes with the rolling slider's and dashpot's dissipation
    // booked: measured 3e-6 of the initial kinetic energy, bound 1e-4.
    // The energy balance closes with the rolling slider's and dashpot's dissipation
    // booked, for any rolling damping: measured within 1e-9 J of the initial
    // kinetic energy's 1.6e-3 J; bound 1e-6 of it.
    let m = Material::default().mass(R);
    let ke0 = 0.75 * m * v0 * v0;
    for damping in [0.0, 5.0, 50.0] {
        let (tracked, _) = run(Some(RollingResistance { damping, ..rolling }), true);
        let e = tracked.energy().unwrap();
        let drift = e.total() - tracked_initial(&tracked);
        eprintln!("rolling damping {damping}: drift {drift:.3e} J of {ke0:.3e} J, {e:?}");
        assert!(e.dissipated_rolling > 0.9 * ke0, "{e:?}");
        assert!(drift.abs() < 1e-6 * ke0, "damping {damping}: {drift}");
    }
}

/// The total energy of the first tracked step (what growth checks compare against).
fn tracked_initial(sim: &Simulation) -> f64 {
    sim.state().initial_energy.expect("energy is tracked")
}

/// The law of the rolling tests: frictional with rolling resistance and local
/// damping, and under the linear model its two dashpots.
fn rolling_law(model: ContactModel) -> (Material, Damping) {
    let linear = model == ContactModel::Linear;
    let material = Material {
        model,
        kn: if linear { 5e6 } else { 5e9 },
        ks: if linear { 2e6 } else { 5e8 },
        friction: 0.4,
        wall_friction: 0.3,
        rolling: Some(RollingResistance {
            stiffness: 2e5,
            damping: 1.0,
            friction: 0.2,
        }),
        ..Material::default()
    };
    let damping = Damping {
        local: 0.1,
        normal_ratio: if linear { 0.2 } else { 0.0 },
        shear_ratio: if linear { 0.1 } else { 0.0 },
        ..Damping::default()
    };
    (material, damping)
}

/// A frictional packing with rolling resistance and linear contacts, between two
/// walls, the top one moving in: the state taken halfway and restored continues bit
/// for bit, and 1, 2 and 4 threads give the same bits; the scalar kernel (energy
/// tracked) gives the lane kernel's trajectory.
#[test]
fn rolling_and_linear_runs_are_deterministic_and_resume_bit_for_bit() {
    let scene = |model: ContactModel, track: bool| {
        let mut s = dense_periodic(40, 30, 0.0099, 2e-4, 0.2, 9);
        s.periodic.y = None;
        let ys: Vec<f64> = s.positions.iter().map(|p| p[1]).collect();
        let lo = ys.iter().cloned().fold(f64::MAX, f64::min);
        let hi = ys.iter().cloned().fold(f64::MIN, f64::max);
        let mut top = Wall::new([0.0, hi + 0.005], [0.0, -1.0]);
        top.velocity = [0.0, -0.05];
        s.walls = vec![Wall::new([0.0, lo - 0.005], [0.0, 1.0]), top];
        (s.material, s.damping) = rolling_law(model);
        common::track_energy(&mut s, track);
        s
    };
    for model in [ContactModel::Linear, ContactModel::Hertz] {
        let run = |threads: usize, track: bool| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut sim = Simulation::new(scene(model, track)).unwrap();
                sim.run(600).unwrap();
                let half = sim.state();
                sim.run(600).unwrap();
                let mut resumed = Simulation::from_state(half).unwrap();
                resumed.run(600).unwrap();
                assert!(sim.rebuilds() > 2);
                assert_eq!(sim.positions(), resumed.positions(), "resumed");
                assert_eq!(sim.spins(), resumed.spins(), "resumed");
                assert_eq!(sim.state().lists, resumed.state().lists, "resumed lists");
                let lists = sim.state().lists;
                assert!(lists.pair_rolling.iter().filter(|&&x| x != 0.0).count() > 100);
                (sim.positions(), sim.velocities(), sim.spins(), lists)
            })
        };
        let one = run(1, false);
        assert_eq!(one, run(2, false), "{model:?}, 2 threads");
        assert_eq!(one, run(4, false), "{model:?}, 4 threads");
        let tracked = run(2, true);
        assert_eq!(
            (&one.0, &one.1, &one.2),
            (&tracked.0, &tracked.1, &tracked.2),
            "{model:?}: scalar kernel against lanes"
        );
    }
}

/// A linear, damped, rolling-resistant packing saved to a simulation file (HDF5) and
/// loaded continues bit for bit: the model, its damping ratios, the rolling
/// parameters, the rolling displacements and the rolling energies are in the file.
#[test]
fn linear_rolling_simulation_file_round_trips() {
    let mut s = dense_periodic(20, 20, 0.0099, 2e-4, 0.2, 13);
    (s.material, s.damping) = rolling_law(ContactModel::Linear);
    common::track_energy(&mut s, true);
    let mut sim = Simulation::new(s).unwrap();
    sim.run(500).unwrap();
    let dir = std::env::temp_dir().join(format!("granhet-models-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("linear-rolling.h5");
    dem_core::io::save_simulation(&path, &sim, &[], true).unwrap();
    let (mut loaded, _) = dem_core::io::load_simulation(&path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    let (a, b) = (sim.state(), loaded.state());
    assert_eq!(
        (b.contact_model, b.law.normal_ratio, b.law.shear_ratio),
        (ContactModel::Linear, 0.2, 0.1)
    );
    assert!(b.law.rolling.is_some());
    assert_eq!(a.law, b.law);
    assert_eq!(a.lists, b.lists);
    assert_eq!(a.energy, b.energy);
    assert!(a.energy.elastic_rolling > 0.0 && a.energy.dissipated_rolling > 0.0);
    sim.run(500).unwrap();
    loaded.run(500).unwrap();
    assert_eq!(sim.positions(), loaded.positions());
    assert_eq!(sim.spins(), loaded.spins());
    assert_eq!(sim.energy(), loaded.energy());
}

/// Parameters of another model, and combinations the engine does not have, are
/// refused with the field named.
#[test]
fn parameters_of_another_model_are_refused() {
    let base = || {
        let mut s = Scene::new(vec![[0.0, 0.0], [0.02, 0.0]], vec![R, R]);
        s.material.friction = 0.3;
        s
    };
    let field = |s: Scene| match Simulation::new(s) {
        Err(DemError::InvalidParameter { field, .. }) => field,
        other => panic!("expected InvalidParameter, got {other:?}"),
    };
    let mut s = base();
    s.material.model = ContactModel::Linear;
    s.damping.viscous_normal = 1.0;
    assert_eq!(field(s), "damping.viscous_normal");
    let mut s = base();
    s.damping.normal_ratio = 0.3;
    assert_eq!(field(s), "damping.normal_ratio");
    let mut s = base();
    s.damping.shear_ratio = -0.1;
    assert_eq!(field(s), "damping.shear_ratio");
    let rolling = RollingResistance {
        stiffness: 1e5,
        damping: 0.0,
        friction: 0.1,
    };
    let mut s = base();
    s.material.rolling = Some(RollingResistance {
        stiffness: 0.0,
        ..rolling
    });
    assert_eq!(field(s), "material.rolling.stiffness");
    let mut s = base();
    s.material.rolling = Some(rolling);
    s.material.friction = 0.0;
    assert_eq!(field(s), "material.rolling");
    let mut s = base();
    s.material.rolling = Some(rolling);
    s.physics = Some(Physics {
        rotation: false,
        ..s.physics()
    });
    assert_eq!(field(s), "material.rolling");
    let mut s = base();
    s.material.rolling = Some(rolling);
    s.physics = Some(Physics {
        rolling: false,
        ..s.physics()
    });
    assert_eq!(field(s), "physics.rolling");
    let mut s = base();
    s.material.model = ContactModel::Linear;
    s.material.contact_convention = ContactConvention::Lammps;
    assert_eq!(field(s), "material.contact_convention");
    // The linear model with its own damping runs.
    let mut s = base();
    s.material.model = ContactModel::Linear;
    s.material.kn = 1e6;
    s.damping.normal_ratio = 0.3;
    s.damping.shear_ratio = 0.3;
    assert!(Simulation::new(s).unwrap().physics().viscous_damping);
}
