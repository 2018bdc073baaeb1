//! One step of a dense periodic packing (hexagonal, spacing 0.99 d, every disk with
//! six contacts, jitter 2e-4 m, speeds up to 0.05 m/s), for N = 1e3, 1e4, 1e5, with
//! the general frictional kernel and with the frictionless, rotation-free one.
//!
//! `cargo bench -p dem-core --bench step`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dem_core::rng::Rng;
use dem_core::{
    Damping, Material, Periodic, Physics, Scene, Simulation, TimeStep, hexagonal_lattice, perturb,
};

fn packing(side: usize, frictional: bool) -> Scene {
    let lat = hexagonal_lattice(side, side, 0.0099, [0.0, 0.0]);
    let mut rng = Rng::new(1);
    let mut pos = lat.positions;
    perturb(&mut pos, 2e-4, &mut rng);
    let [x0, y0, x1, y1] = lat.bounds;
    for p in pos.iter_mut() {
        p[0] = (p[0] - x0).rem_euclid(x1 - x0) + x0;
        p[1] = (p[1] - y0).rem_euclid(y1 - y0) + y0;
    }
    let n = pos.len();
    let velocities = (0..n)
        .map(|_| [rng.range(-0.05, 0.05), rng.range(-0.05, 0.05)])
        .collect();
    let mut material = Material::default();
    if !frictional {
        material.friction = 0.0;
    }
    Scene {
        positions: pos,
        radii: vec![0.005; n],
        velocities,
        material,
        damping: Damping::none(),
        time_step: TimeStep::Fixed(1e-6),
        periodic: Periodic {
            x: Some([x0, x1]),
            y: Some([y0, y1]),
        },
        physics: Some(Physics {
            friction: frictional,
            rotation: frictional,
            viscous_damping: false,
            track_energy: false,
        }),
        ..Scene::default()
    }
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    for side in [32usize, 100, 316] {
        let n = (side * side) as u64;
        group.throughput(Throughput::Elements(n));
        for (name, frictional) in [("frictional", true), ("frictionless", false)] {
            let mut sim = Simulation::new(packing(side, frictional)).unwrap();
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| sim.step().unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
