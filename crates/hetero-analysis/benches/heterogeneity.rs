//! Heterogeneous degrees (exact 6-nearest search included) of N random disks, swept over N.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hetero_analysis::{Boundary, HeterogeneityParams, SplitMix64, heterogeneity, k_nearest};

/// N disk centres uniform in a square sized for about one disk of unit diameter per unit area.
fn random_disks(n: usize, seed: u64) -> (Vec<[f64; 2]>, Vec<f64>) {
    let side = (n as f64).sqrt();
    let mut rng = SplitMix64::new(seed);
    let pos = (0..n)
        .map(|_| [rng.uniform(0.0, side), rng.uniform(0.0, side)])
        .collect();
    (pos, vec![0.5; n])
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("heterogeneity");
    g.sample_size(10);
    for n in [10_000usize, 100_000, 1_000_000] {
        let (pos, radii) = random_disks(n, 1);
        let side = (n as f64).sqrt();
        let b = Boundary::Box {
            min: [0.0, 0.0],
            max: [side, side],
        };
        g.bench_with_input(BenchmarkId::new("h_r_h_t_6_nearest", n), &n, |bch, _| {
            bch.iter(|| {
                heterogeneity(black_box(&pos), &radii, &b, &HeterogeneityParams::default()).unwrap()
            })
        });
        g.bench_with_input(BenchmarkId::new("k_nearest_6", n), &n, |bch, _| {
            bch.iter(|| k_nearest(black_box(&pos), 6).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
