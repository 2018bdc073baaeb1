//! Results are bitwise identical for 1, 2 and 4 threads: forces are computed per
//! pair into a buffer and gathered per particle in a fixed order, and every sum runs
//! over fixed chunks combined in order. Tracking energy takes the scalar contact
//! kernel, not tracking it the lane kernel; both give the same trajectory.

mod common;

use common::dense_periodic;
use dem_core::{Material, Simulation, Wall};

/// Everything the run produces that must not depend on the thread count.
type Outcome = (
    Vec<[f64; 2]>,
    Vec<[f64; 2]>,
    Vec<f64>,
    Option<f64>,
    u64,
    [f64; 2],
);

fn run(threads: usize, track: bool) -> Outcome {
    run_with(threads, track, true, 0.0)
}

fn run_with(threads: usize, track: bool, friction: bool, viscous: f64) -> Outcome {
    // 60 x 60 = 3600 disks: several chunks of the parallel loops.
    let mut scene = dense_periodic(60, 60, 0.0099, 2e-4, 0.2, 21);
    scene.material = Material::default();
    scene.periodic.y = None;
    let ys: Vec<f64> = scene.positions.iter().map(|p| p[1]).collect();
    let (lo, hi) = (
        ys.iter().cloned().fold(f64::MAX, f64::min),
        ys.iter().cloned().fold(f64::MIN, f64::max),
    );
    let mut top = Wall::new([0.0, hi + 0.005], [0.0, -1.0]);
    top.velocity = [0.0, -0.05];
    scene.walls = vec![Wall::new([0.0, lo - 0.005], [0.0, 1.0]), top];
    scene.damping.viscous_normal = viscous;
    if !friction {
        scene.material.friction = 0.0;
        scene.material.wall_friction = 0.0;
    }
    let mut physics = scene.physics();
    physics.track_energy = track;
    if !friction {
        // The frictionless, rotation-free engine (its own lane kernel and gather).
        physics.friction = false;
        physics.rotation = false;
    }
    scene.physics = Some(physics);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(scene).unwrap();
        sim.run(1000).unwrap();
        assert!(
            sim.rebuilds() > 2,
            "rebuilds and re-sorting must be exercised"
        );
        let e = sim.energy().map(|e| e.total());
        (
            sim.positions(),
            sim.velocities(),
            sim.spins(),
            e,
            sim.stats().contacts,
            sim.walls()[0].force,
        )
    })
}

#[test]
fn bitwise_equal_for_1_2_4_threads() {
    let one = run(1, true);
    assert!(one.3.is_some());
    assert_eq!(one, run(2, true));
    assert_eq!(one, run(4, true));
    let lanes = run(1, false);
    assert_eq!(lanes, run(2, false));
    assert_eq!(lanes, run(4, false));
}

#[test]
fn lane_kernel_gives_the_scalar_kernels_trajectory() {
    let scalar = run(2, true);
    let lanes = run(2, false);
    assert_eq!(lanes.3, None);
    assert_eq!(
        (&lanes.0, &lanes.1, &lanes.2),
        (&scalar.0, &scalar.1, &scalar.2)
    );
    assert_eq!((lanes.4, lanes.5), (scalar.4, scalar.5));
}

#[test]
fn frictionless_lane_kernel_gives_the_scalar_kernels_trajectory() {
    let scalar = run_with(2, true, false, 0.0);
    let lanes = run_with(2, false, false, 0.0);
    assert_eq!((&lanes.0, &lanes.1), (&scalar.0, &scalar.1));
    assert_eq!((lanes.4, lanes.5), (scalar.4, scalar.5));
}

#[test]
fn viscous_lane_kernel_gives_the_scalar_kernels_trajectory() {
    // Viscous normal damping on the frictional engine: the lanes gather inverse masses.
    let scalar = run_with(2, true, true, 10.0);
    let lanes = run_with(2, false, true, 10.0);
    assert_eq!(
        (&lanes.0, &lanes.1, &lanes.2),
        (&scalar.0, &scalar.1, &scalar.2)
    );
    assert_eq!((lanes.4, lanes.5), (scalar.4, scalar.5));
    // The damping term ran (mild at this coefficient, but the bits differ from the
    // undamped run).
    assert_ne!(lanes.0, run(2, false).0);
}
