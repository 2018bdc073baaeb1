//! Scenes shared by the integration tests.
#![allow(dead_code)]

use std::collections::BTreeMap;

use dem_core::io::state::{Values, to_arrays};
use dem_core::protocol::ProtocolState;
use dem_core::{Damping, Material, Scene, periodic_hex_packing};

/// Radius of the paper's disks, m.
pub const R: f64 = 0.005;

/// A periodic hexagonal packing of `nx * ny` disks of radius `R` at `spacing`
/// (below 2R: every disk starts with six overlapping neighbours), perturbed by up to
/// `jitter` and given random velocities up to `speed`.
pub fn dense_periodic(
    nx: usize,
    ny: usize,
    spacing: f64,
    jitter: f64,
    speed: f64,
    seed: u64,
) -> Scene {
    Scene {
        material: Material {
            friction: 0.0,
            ..Material::default()
        },
        damping: Damping::none(),
        ..periodic_hex_packing(nx, ny, spacing, R, jitter, speed, seed)
    }
}

/// Declares the scene's physics (as it requires them) with energy tracking `on`.
pub fn track_energy(scene: &mut Scene, on: bool) {
    let mut physics = scene.physics();
    physics.track_energy = on;
    scene.physics = Some(physics);
}

/// Maximum of |E(t) - E0| / E0 over `steps` steps (energy tracking switched on).
pub fn max_energy_error(scene: Scene, steps: u64) -> f64 {
    let mut scene = scene;
    track_energy(&mut scene, true);
    let mut sim = dem_core::Simulation::new(scene).unwrap();
    sim.step().unwrap();
    let e0 = sim.energy().unwrap().total();
    let mut worst = 0.0f64;
    for _ in 1..steps {
        sim.step().unwrap();
        let e = sim.energy().unwrap().total();
        worst = worst.max((e - e0).abs() / e0);
    }
    worst
}

/// A protocol state as bit patterns, so `-0.0 != 0.0` and NaN payloads count (`==` on
/// f64 would call NaN unequal to itself and -0.0 equal to 0.0).
pub fn bits(s: &ProtocolState) -> BTreeMap<&'static str, Vec<u64>> {
    to_arrays(s)
        .into_iter()
        .map(|a| {
            let v = match a.values {
                Values::F64(v) => v.iter().map(|x| x.to_bits()).collect(),
                Values::I64(v) => v.iter().map(|&x| x as u64).collect(),
            };
            (a.name, v)
        })
        .collect()
}
