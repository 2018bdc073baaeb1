//! "Model only what the scene requires": the frictionless kernel keeps no history and
//! computes no torque, yet gives the same trajectory, to the bit, as the general
//! kernel running the same scene with `mu = 0`.

mod common;

use common::dense_periodic;
use dem_core::{Material, Physics, Simulation};

#[test]
fn frictionless_kernel_matches_general_kernel_with_zero_friction() {
    let mut scene = dense_periodic(16, 16, 0.0099, 2e-4, 1.0, 5);
    scene.material = Material {
        friction: 0.0,
        ..Material::default()
    };
    scene.damping.local = 0.2;
    let derived = scene.physics();
    assert!(!derived.friction, "mu = 0 derives the frictionless kernel");
    let mut general = scene.clone();
    general.physics = Some(Physics {
        friction: true,
        rotation: true,
        ..derived
    });
    let mut a = Simulation::new(scene).unwrap();
    let mut b = Simulation::new(general).unwrap();
    assert!(
        a.heap_bytes() < b.heap_bytes(),
        "no history or torque storage"
    );
    for _ in 0..2000 {
        a.step().unwrap();
        b.step().unwrap();
    }
    assert!(a.rebuilds() > 1, "the run must cross list rebuilds");
    assert_eq!(a.positions(), b.positions());
    assert_eq!(a.velocities(), b.velocities());
    assert_eq!(a.dt(), b.dt());
    assert!(b.spins().iter().all(|&w| w == 0.0));
}
