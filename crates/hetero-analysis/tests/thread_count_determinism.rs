//! Every parallel analysis gives bitwise-identical results on rayon pools of 1, 2 and 4 threads.

mod common;

use common::*;
use hetero_analysis::{
    Boundary, Contacts, ForceChainParams, HeterogeneityParams, SizeStudyParams, SplitMix64,
    StrainParams, couple_stress_size_study, force_chains, heterogeneity, k_nearest,
    particle_couple_stress, particle_strain, particle_stress,
};

/// All results of one run, as raw bits.
fn run() -> Vec<u64> {
    let mut rng = SplitMix64::new(2024);
    let pos = jitter(&hex_lattice(120, 120, 1.0, 0.0, [0.5, 0.5]), 0.1, 3);
    let radii: Vec<f64> = pos.iter().map(|_| rng.uniform(0.45, 0.5)).collect();
    let boundary = Boundary::Box {
        min: [0.0, 0.0],
        max: [121.0, 105.0],
    };
    let mut bits = Vec::new();
    let h = heterogeneity(&pos, &radii, &boundary, &HeterogeneityParams::default()).unwrap();
    bits.extend(h.h_r.iter().chain(&h.h_t).map(|v| v.to_bits()));
    bits.push(h.mean_h_r.to_bits());
    bits.push(h.mean_h_t.to_bits());
    let nb = k_nearest(&pos, 6).unwrap();
    bits.extend(nb.indices().iter().map(|&i| i as u64));
    let cur: Vec<[f64; 2]> = pos
        .iter()
        .map(|p| {
            [
                1.01 * p[0] + 0.002 * p[1] + 0.01 * rng.normal(),
                0.98 * p[1],
            ]
        })
        .collect();
    let s = particle_strain(&pos, &cur, &nb, &StrainParams::default()).unwrap();
    bits.extend(
        s.max_shear
            .iter()
            .chain(&s.d2min)
            .chain(&s.rotation)
            .map(|v| v.to_bits()),
    );
    let pairs = pairs_within_fast(&pos, 1.2);
    let points = midpoints(&pos, &pairs);
    let forces: Vec<[f64; 2]> = pairs
        .iter()
        .map(|_| [rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)])
        .collect();
    let c = Contacts::new(&pairs, &points, &forces);
    for t in particle_stress(&pos, &radii, &c, 1.0).unwrap() {
        bits.extend(t.iter().flatten().map(|v| v.to_bits()));
    }
    for m in particle_couple_stress(&pos, &radii, &c, 1.0).unwrap() {
        bits.extend(m.iter().map(|v| v.to_bits()));
    }
    let study = couple_stress_size_study(
        &pos,
        &radii,
        &c,
        &boundary,
        &SizeStudyParams {
            mean_stress: Some(1.0),
            ..Default::default()
        },
    )
    .unwrap();
    bits.extend(
        study
            .j_of_mean
            .iter()
            .chain(&study.mean_of_j)
            .map(|v| v.to_bits()),
    );
    let fc = force_chains(&pos, &radii, &c, &ForceChainParams::default()).unwrap();
    for ch in &fc.chains {
        bits.extend(ch.particles.iter().map(|&p| p as u64));
        bits.push(ch.length.to_bits());
    }
    bits
}

#[test]
fn bitwise_identical_for_1_2_4_threads() {
    let results: Vec<Vec<u64>> = [1, 2, 4]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(run)
        })
        .collect();
    assert!(results[0].len() > 100_000);
    assert_eq!(results[0], results[1], "1 vs 2 threads");
    assert_eq!(results[0], results[2], "1 vs 4 threads");
}
