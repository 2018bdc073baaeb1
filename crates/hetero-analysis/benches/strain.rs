//! Particle strain (best-fit F, all measures, D2min) of N particles with fixed 6-nearest neighbours.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hetero_analysis::{SplitMix64, StrainParams, k_nearest, particle_strain};

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("particle_strain");
    g.sample_size(10);
    for n in [100_000usize, 1_000_000] {
        let side = (n as f64).sqrt();
        let mut rng = SplitMix64::new(2);
        let reference: Vec<[f64; 2]> = (0..n)
            .map(|_| [rng.uniform(0.0, side), rng.uniform(0.0, side)])
            .collect();
        let current: Vec<[f64; 2]> = reference
            .iter()
            .map(|p| {
                [
                    1.01 * p[0] + 0.003 * p[1] + 0.01 * rng.normal(),
                    0.985 * p[1] + 0.01 * rng.normal(),
                ]
            })
            .collect();
        let nb = k_nearest(&reference, 6).unwrap();
        g.bench_with_input(BenchmarkId::new("fixed_6_neighbours", n), &n, |bch, _| {
            bch.iter(|| {
                particle_strain(
                    black_box(&reference),
                    &current,
                    &nb,
                    &StrainParams::default(),
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
