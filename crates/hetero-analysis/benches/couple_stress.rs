//! Couple-stress size study: 50 radii x 100 centres on a packing of N particles with contacts.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use hetero_analysis::{
    Boundary, Contacts, SizeStudyParams, SplitMix64, couple_stress_size_study, k_nearest,
};

/// Hexagonal packing of unit disks with every touching pair in contact, normal force 1 N
/// and a random tangential force in [-0.3, 0.3] N.
#[allow(clippy::type_complexity)]
fn packing(
    n_side: usize,
) -> (
    Vec<[f64; 2]>,
    Vec<f64>,
    Vec<[usize; 2]>,
    Vec<[f64; 2]>,
    Vec<[f64; 2]>,
    [f64; 2],
) {
    let h = 3f64.sqrt() / 2.0;
    let mut pos = Vec::with_capacity(n_side * n_side);
    for j in 0..n_side {
        for i in 0..n_side {
            pos.push([
                0.5 + i as f64 + if j % 2 == 1 { 0.5 } else { 0.0 },
                0.5 + j as f64 * h,
            ]);
        }
    }
    let nb = k_nearest(&pos, 6).unwrap();
    let mut rng = SplitMix64::new(3);
    let (mut pairs, mut points, mut forces) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..pos.len() {
        for &j in nb.of(i) {
            let (dx, dy) = (pos[j][0] - pos[i][0], pos[j][1] - pos[i][1]);
            let l = dx.hypot(dy);
            if j > i && l < 1.001 {
                let n = [dx / l, dy / l];
                let w = rng.uniform(-0.3, 0.3);
                pairs.push([i, j]);
                points.push([pos[i][0] + 0.5 * n[0], pos[i][1] + 0.5 * n[1]]);
                forces.push([-n[0] - w * n[1], -n[1] + w * n[0]]);
            }
        }
    }
    let radii = vec![0.5; pos.len()];
    let top = [n_side as f64 + 0.5, (n_side - 1) as f64 * h + 1.0];
    (pos, radii, pairs, points, forces, top)
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("couple_stress_size_study");
    g.sample_size(10);
    for n_side in [100usize, 317] {
        let (pos, radii, pairs, points, forces, top) = packing(n_side);
        let contacts = Contacts::new(&pairs, &points, &forces);
        let b = Boundary::Box {
            min: [0.0, 0.0],
            max: top,
        };
        let params = SizeStudyParams::default();
        g.bench_with_input(
            BenchmarkId::new("50_radii_100_centres", pos.len()),
            &pos.len(),
            |bch, _| {
                bch.iter(|| {
                    couple_stress_size_study(black_box(&pos), &radii, &contacts, &b, &params)
                        .unwrap()
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
