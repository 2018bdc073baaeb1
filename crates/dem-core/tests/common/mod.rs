//! Scenes shared by the integration tests.
#![allow(dead_code)]

use dem_core::rng::Rng;
use dem_core::{Damping, Material, Periodic, Scene, hexagonal_lattice, perturb};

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
    let lat = hexagonal_lattice(nx, ny, spacing, [0.0, 0.0]);
    let mut rng = Rng::new(seed);
    let mut pos = lat.positions;
    perturb(&mut pos, jitter, &mut rng);
    let [x0, y0, x1, y1] = lat.bounds;
    for p in pos.iter_mut() {
        p[0] = (p[0] - x0).rem_euclid(x1 - x0) + x0;
        p[1] = (p[1] - y0).rem_euclid(y1 - y0) + y0;
    }
    let vel = (0..pos.len())
        .map(|_| [rng.range(-speed, speed), rng.range(-speed, speed)])
        .collect();
    let n = pos.len();
    Scene {
        positions: pos,
        radii: vec![R; n],
        velocities: vel,
        material: Material {
            friction: 0.0,
            ..Material::default()
        },
        damping: Damping::none(),
        periodic: Periodic {
            x: Some([x0, x1]),
            y: Some([y0, y1]),
        },
        seed,
        ..Scene::default()
    }
}

/// Maximum of |E(t) - E0| / E0 over `steps` steps (energy tracking switched on).
pub fn max_energy_error(scene: Scene, steps: u64) -> f64 {
    let mut scene = scene;
    let mut physics = scene.physics();
    physics.track_energy = true;
    scene.physics = Some(physics);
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
