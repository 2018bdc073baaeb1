//! One step of a dense periodic packing (hexagonal, spacing 0.99 d, every disk with
//! six contacts, jitter 2e-4 m, speeds up to 0.05 m/s), for N = 1e3, 1e4, 1e5, with
//! the general frictional kernel and with the frictionless, rotation-free one.
//!
//! `cargo bench -p dem-core --bench step`

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dem_core::{Simulation, dense_periodic_packing};

fn step(c: &mut Criterion) {
    // The bench thread steps the simulation as one of the pool's threads (as the
    // granhet command does); an error means a pool exists already, which is kept.
    let _ = rayon::ThreadPoolBuilder::new()
        .use_current_thread()
        .build_global();
    let mut group = c.benchmark_group("step");
    group.sample_size(20);
    for side in [32usize, 100, 316] {
        let n = (side * side) as u64;
        group.throughput(Throughput::Elements(n));
        for (name, frictional) in [("frictional", true), ("frictionless", false)] {
            let mut sim =
                Simulation::new(dense_periodic_packing(side, side, 0.05, frictional)).unwrap();
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| sim.step().unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
