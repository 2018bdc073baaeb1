//! The demo scene: disks rain into a box under gravity and settle with friction and
//! local damping. It exercises walls, gravity, friction, rotation and damping, and
//! ends with a physical check anyone can read: the floor carries the weight.

use dem_core::rng::Rng;
use dem_core::{Damping, Material, Physics, Scene, Simulation, Wall};

/// Parameters of the demo.
#[derive(Debug, Clone, Copy)]
pub struct DemoParams {
    /// Number of disks.
    pub particles: usize,
    /// Seed of the initial arrangement.
    pub seed: u64,
    /// Largest number of steps.
    pub max_steps: u64,
}

/// What the demo reports.
#[derive(Debug, Clone)]
pub struct DemoReport {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time, s.
    pub time: f64,
    /// Wall-clock time, s.
    pub wall_seconds: f64,
    /// Particle-steps per second.
    pub throughput: f64,
    /// Total weight of the disks, N.
    pub weight: f64,
    /// Vertical force on the floor, N.
    pub floor_force: f64,
    /// Unbalanced-force ratio at the end.
    pub unbalanced_ratio: f64,
    /// Coordination number (contacts per disk, walls included) at the end.
    pub coordination: f64,
    /// Energy balance at the end.
    pub energy: dem_core::EnergyBalance,
    /// Drift of the balance (kinetic + elastic + dissipated - work done) from the
    /// first step to the end, relative to the work of gravity.
    pub balance_error: f64,
}

/// Builds the demo scene: disks of radius 4–6 mm on a jittered grid in a box 0.5 m
/// wide, above the floor.
pub fn demo_scene(p: &DemoParams) -> Scene {
    let mut rng = Rng::new(p.seed);
    let width = 0.5;
    let pitch = 0.0135;
    let per_row = (width / pitch) as usize - 1;
    let mut positions = Vec::with_capacity(p.particles);
    let mut radii = Vec::with_capacity(p.particles);
    for k in 0..p.particles {
        let (i, j) = (k % per_row, k / per_row);
        positions.push([
            pitch * (i as f64 + 1.0) + rng.range(-5e-4, 5e-4),
            pitch * (j as f64 + 1.0),
        ]);
        radii.push(rng.range(0.004, 0.006));
    }
    let height = pitch * (p.particles / per_row + 2) as f64;
    let velocities = (0..p.particles)
        .map(|_| [rng.range(-0.1, 0.1), rng.range(-0.1, 0.1)])
        .collect();
    // SPEC's material: kn 5e9, ks 5e8, friction 0.3, frictionless walls.
    let material = Material::default();
    Scene {
        positions,
        radii,
        velocities,
        material,
        damping: Damping {
            local: 0.3,
            ..Damping::default()
        },
        gravity: [0.0, -9.81],
        walls: Wall::rectangle(0.0, 0.0, width, height).to_vec(),
        physics: Some(Physics {
            friction: true,
            rotation: true,
            viscous_damping: false,
            rolling: false,
            track_energy: true,
        }),
        seed: p.seed,
        ..Scene::default()
    }
}

/// Runs the demo until the packing is at rest (unbalanced-force ratio below 1e-3
/// after the disks have landed) or `max_steps`, calling `progress` every 1000 steps.
pub fn run_demo(
    p: &DemoParams,
    mut progress: impl FnMut(&Simulation),
) -> Result<DemoReport, dem_core::DemError> {
    let scene = demo_scene(p);
    let material = scene.material;
    let weight: f64 = scene.radii.iter().map(|&r| material.mass(r) * 9.81).sum();
    let mut sim = Simulation::new(scene)?;
    let start = std::time::Instant::now();
    sim.step()?;
    let e0 = sim.energy().map_or(0.0, |e| e.total());
    while sim.step_count() < p.max_steps {
        sim.run(1000)?;
        progress(&sim);
        let st = sim.stats();
        if sim.time() > 0.2 && st.unbalanced_force_ratio(sim.len()) < 1e-3 {
            break;
        }
    }
    let wall_seconds = start.elapsed().as_secs_f64();
    let st = sim.stats();
    let energy = sim.energy().unwrap_or_default();
    Ok(DemoReport {
        steps: sim.step_count(),
        time: sim.time(),
        wall_seconds,
        throughput: (sim.len() as f64 * sim.step_count() as f64) / wall_seconds,
        weight,
        floor_force: -sim.walls()[0].force[1],
        unbalanced_ratio: st.unbalanced_force_ratio(sim.len()),
        coordination: (2 * st.contacts + st.wall_contacts) as f64 / sim.len() as f64,
        balance_error: (energy.total() - e0) / energy.external_work.abs().max(f64::MIN_POSITIVE),
        energy,
    })
}
