//! Couple stress: zero cases, origin independence under torque balance, and the two size-study curves.

mod common;

use std::collections::BTreeMap;

use common::*;
use hetero_analysis::{
    AnalysisError, Boundary, Contacts, Region, SizeStudyParams, SplitMix64, contact_neighbors,
    couple_invariants, couple_stress_size_study, particle_couple_stress, region_couple_stress,
    region_couple_stress_about,
};

/// Forces on `i` for each pair `[i, j]`: normal `-fn * n` plus tangential `w * t`, with
/// `n` the unit vector i -> j and `t = (-n_y, n_x)`. The tangential value `w` gives both
/// particles the torque `R w` (Newton's third law keeps its sign).
fn forces(pos: &[[f64; 2]], pairs: &[[usize; 2]], fnorm: &[f64], w: &[f64]) -> Vec<[f64; 2]> {
    pairs
        .iter()
        .enumerate()
        .map(|(c, &[i, j])| {
            let n = unit(pos, i, j);
            [
                -fnorm[c] * n[0] - w[c] * n[1],
                -fnorm[c] * n[1] + w[c] * n[0],
            ]
        })
        .collect()
}

/// A random tangential field with every particle's torque balanced: a sum over the
/// lattice's rhombi (two triangles sharing an edge i-j, apexes k and l) of the cycle
/// `+a` on i-k, `-a` on k-j, `+a` on j-l, `-a` on l-i, `a` uniform in [-1, 1].
fn balanced_field(pos: &[[f64; 2]], pairs: &[[usize; 2]], seed: u64) -> Vec<f64> {
    let mut rng = SplitMix64::new(seed);
    let index: BTreeMap<[usize; 2], usize> =
        pairs.iter().enumerate().map(|(c, &p)| (p, c)).collect();
    let nb = contact_neighbors(pos.len(), pairs).unwrap();
    let key = |a: usize, b: usize| index[&[a.min(b), a.max(b)]];
    let mut w = vec![0.0; pairs.len()];
    for &[i, j] in pairs {
        let common: Vec<usize> = nb
            .of(i)
            .iter()
            .copied()
            .filter(|k| nb.of(j).contains(k))
            .collect();
        if common.len() != 2 {
            continue;
        }
        let (k, l) = (common[0], common[1]);
        let a = rng.uniform(-1.0, 1.0);
        // Orientation of each edge's value is "torque on both ends", so signs are per edge.
        w[key(i, k)] += a;
        w[key(k, j)] -= a;
        w[key(j, l)] += a;
        w[key(l, i)] -= a;
    }
    w
}

fn torque_sums(
    pos: &[[f64; 2]],
    pairs: &[[usize; 2]],
    points: &[[f64; 2]],
    f: &[[f64; 2]],
) -> Vec<f64> {
    let mut t = vec![0.0; pos.len()];
    for (c, &[i, j]) in pairs.iter().enumerate() {
        for (p, s) in [(i, 1.0), (j, -1.0)] {
            let r = [points[c][0] - pos[p][0], points[c][1] - pos[p][1]];
            t[p] += r[0] * s * f[c][1] - r[1] * s * f[c][0];
        }
    }
    t
}

#[test]
fn invariants_on_the_3x3_embedding() {
    let inv = couple_invariants([3.0, -4.0]);
    assert_eq!(inv.tr_mu_mu_t, 25.0);
    assert_eq!(inv.tr_mu_squared, 0.0);
    assert_eq!(inv.trace_squared, 0.0);
    assert_eq!(inv.j, 12.5);
}

/// Frictionless (purely normal) forces with contact points on the line of centres:
/// `M_c = r_c x f_c` vanishes up to the rounding of the contact point, ~1e-16 |r||f|.
/// Compared with a tangential force of 1 % of the normal one, the couple stress is
/// smaller by more than 1e10.
#[test]
fn frictionless_contacts_give_zero() {
    let mut rng = SplitMix64::new(1);
    let pos = jitter(&hex_lattice(20, 20, 1.0, 0.0, [0.0, 0.0]), 0.02, 3);
    let pairs = pairs_within(&pos, 1.1);
    let radii = vec![0.5; pos.len()];
    let points: Vec<[f64; 2]> = pairs
        .iter()
        .map(|&[i, j]| {
            let n = unit(&pos, i, j);
            [pos[i][0] + 0.5 * n[0], pos[i][1] + 0.5 * n[1]]
        })
        .collect();
    let fnorm: Vec<f64> = pairs.iter().map(|_| rng.uniform(0.5, 2.0)).collect();
    let zero = vec![0.0; pairs.len()];
    let f = forces(&pos, &pairs, &fnorm, &zero);
    let c = Contacts::new(&pairs, &points, &f);
    let mu = particle_couple_stress(&pos, &radii, &c, 1.0).unwrap();
    let max0 = mu.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let wt: Vec<f64> = pairs.iter().map(|_| rng.uniform(-0.01, 0.01)).collect();
    let f1 = forces(&pos, &pairs, &fnorm, &wt);
    let mu1 =
        particle_couple_stress(&pos, &radii, &Contacts::new(&pairs, &points, &f1), 1.0).unwrap();
    let max1 = mu1.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(max1 > 1e-4, "friction gives a couple stress: {max1}");
    assert!(
        max0 < 1e-10 * max1,
        "frictionless {max0} vs frictional {max1}"
    );
    let reg = region_couple_stress(
        &pos,
        &radii,
        &c,
        &Region::Circle {
            centre: [10.0, 8.0],
            radius: 5.0,
        },
        1.0,
    )
    .unwrap();
    assert!(reg.mu[0].abs() < 1e-14 && reg.mu[1].abs() < 1e-14);
}

/// A uniform torque-balanced tangential field on a hexagonal lattice: value 2 on contacts
/// along 0 degrees, -1 along 60 and 120 degrees (the same on the opposite contacts, as
/// Newton's third law requires), so each particle's torques cancel. Each interior
/// particle's `mu_p` is `(R^2/A_p) sum_k w_k n_k = 0` because opposite contacts carry the
/// same value; to rounding, 1e-14 against the unit-sized terms.
#[test]
fn uniform_balanced_tangential_field_on_hexagonal_lattice_gives_zero() {
    let pos = hex_lattice(16, 16, 1.0, 0.0, [0.0, 0.0]);
    let pairs = pairs_within(&pos, 1.001);
    let points = midpoints(&pos, &pairs);
    let radii = vec![0.5; pos.len()];
    let w: Vec<f64> = pairs
        .iter()
        .map(|&[i, j]| {
            let n = unit(&pos, i, j);
            let deg = n[1].atan2(n[0]).to_degrees().rem_euclid(180.0);
            if (deg - 0.0).abs() < 1.0 || (deg - 180.0).abs() < 1.0 {
                2.0
            } else {
                -1.0
            }
        })
        .collect();
    let f = forces(&pos, &pairs, &vec![1.0; pairs.len()], &w);
    let torque = torque_sums(&pos, &pairs, &points, &f);
    let nb = contact_neighbors(pos.len(), &pairs).unwrap();
    let interior: Vec<usize> = (0..pos.len()).filter(|&p| nb.of(p).len() == 6).collect();
    assert!(interior.len() > 150);
    for &p in &interior {
        assert!(torque[p].abs() < 1e-14, "torque {}", torque[p]);
    }
    let c = Contacts::new(&pairs, &points, &f);
    let mu = particle_couple_stress(&pos, &radii, &c, 1.0).unwrap();
    for &p in &interior {
        assert!(
            mu[p][0].abs() < 1e-14 && mu[p][1].abs() < 1e-14,
            "{:?}",
            mu[p]
        );
    }
    // Region of interior particles only: zero too.
    let reg = region_couple_stress(
        &pos,
        &radii,
        &c,
        &Region::Circle {
            centre: [7.5, 6.5],
            radius: 4.0,
        },
        1.0,
    )
    .unwrap();
    assert!(couple_invariants(reg.mu).j < 1e-28);
    // Disturb one contact: its two particles now have a couple stress.
    let mut w2 = w.clone();
    let c0 = pairs.iter().position(|&[i, _]| i == interior[40]).unwrap();
    w2[c0] += 0.5;
    let f2 = forces(&pos, &pairs, &vec![1.0; pairs.len()], &w2);
    let mu2 =
        particle_couple_stress(&pos, &radii, &Contacts::new(&pairs, &points, &f2), 1.0).unwrap();
    assert!(couple_invariants(mu2[interior[40]]).j > 1e-4);
}

/// With every particle's torque balanced the region couple stress is the same whatever
/// origin the arms are measured from; without balance it is not. Tolerance 1e-11 of |mu|:
/// an origin 1e2 diameters away multiplies the cancelling terms by ~1e2.
#[test]
fn origin_independent_when_torques_balance() {
    let pos = jitter(&hex_lattice(24, 24, 1.0, 0.0, [0.0, 0.0]), 0.0, 0);
    let pairs = pairs_within(&pos, 1.001);
    let points = midpoints(&pos, &pairs);
    let radii = vec![0.5; pos.len()];
    let w = balanced_field(&pos, &pairs, 7);
    let f = forces(&pos, &pairs, &vec![1.0; pairs.len()], &w);
    let torque = torque_sums(&pos, &pairs, &points, &f);
    assert!(torque.iter().all(|t| t.abs() < 1e-12), "field not balanced");
    let c = Contacts::new(&pairs, &points, &f);
    let region = Region::Circle {
        centre: [12.0, 10.0],
        radius: 6.0,
    };
    let base = region_couple_stress(&pos, &radii, &c, &region, 1.0)
        .unwrap()
        .mu;
    let size = base[0].hypot(base[1]);
    assert!(size > 1e-4, "random field has a couple stress: {size}");
    for origin in [[0.0, 0.0], [12.0, 10.0], [-100.0, 250.0], [1e2, 1e2]] {
        let m = region_couple_stress_about(&pos, &c, &region, origin, 1.0).unwrap();
        assert!(
            (m[0] - base[0]).abs() < 1e-11 * size && (m[1] - base[1]).abs() < 1e-11 * size,
            "{origin:?}: {m:?} vs {base:?}"
        );
    }
    // Unbalanced random tangential forces: the origin matters.
    let mut rng = SplitMix64::new(5);
    let wu: Vec<f64> = pairs.iter().map(|_| rng.uniform(-1.0, 1.0)).collect();
    let fu = forces(&pos, &pairs, &vec![1.0; pairs.len()], &wu);
    let cu = Contacts::new(&pairs, &points, &fu);
    let a = region_couple_stress_about(&pos, &cu, &region, [0.0, 0.0], 1.0).unwrap();
    let b = region_couple_stress_about(&pos, &cu, &region, [50.0, -30.0], 1.0).unwrap();
    assert!((a[0] - b[0]).hypot(a[1] - b[1]) > 1e-2);
}

/// Random torque-balanced field on a 100 x 116 hexagonal lattice: `mu_p` has zero mean and
/// short-range correlation, so the invariant of the region average `J(mu_R)` falls like
/// 1/(particles in R) — by far more than 20x between R = d and R_max ~ 25 d — while the
/// average of the invariant `<J>_R` tends to (solid fraction) x mean J_p and stays within
/// 10 % over the outer half of the radii (its centre-to-centre scatter there is a few %).
#[test]
fn invariant_of_average_decays_while_average_of_invariant_levels_off() {
    let pos = hex_lattice(100, 116, 1.0, 0.0, [0.5, 0.5]);
    let pairs = pairs_within_fast(&pos, 1.001);
    let points = midpoints(&pos, &pairs);
    let radii = vec![0.5; pos.len()];
    let w = balanced_field(&pos, &pairs, 11);
    let f = forces(&pos, &pairs, &vec![1.0; pairs.len()], &w);
    let c = Contacts::new(&pairs, &points, &f);
    let boundary = Boundary::Box {
        min: [0.0, 0.0],
        max: [101.0, 101.0],
    };
    let study =
        couple_stress_size_study(&pos, &radii, &c, &boundary, &SizeStudyParams::default()).unwrap();
    let n = study.radii.len();
    assert_eq!(n, 50);
    assert_eq!(study.centres.len(), 100);
    assert!((study.radii[0] - 1.0).abs() < 1e-12);
    // Centres lie in the central half, at least 25.25 from each wall of the 101-wide box.
    assert!(
        study.radii[n - 1] >= 25.25 && study.radii[n - 1] < 30.0,
        "R_max {}",
        study.radii[n - 1]
    );
    assert!(study.mean_stress > 0.0);
    let decay = study.j_of_mean[n - 1] / study.j_of_mean[0];
    assert!(decay < 0.05, "J(mu_R) decays: ratio {decay}");
    let last = study.mean_of_j[n - 1];
    for k in n / 2..n {
        assert!(
            (study.mean_of_j[k] / last - 1.0).abs() < 0.1,
            "<J> at R={}: {} vs {last}",
            study.radii[k],
            study.mean_of_j[k]
        );
    }
    // The average of the invariant bounds the invariant of the average (Jensen; the
    // weights sum to the solid fraction < 1).
    for k in 0..n {
        assert!(study.j_of_mean[k] <= study.mean_of_j[k] * (1.0 + 1e-12));
    }
    let size = study
        .characterization_size
        .expect("a characterization size");
    let k = study.radii.iter().position(|&r| r == size).unwrap();
    assert!(study.ratio[k..].iter().all(|&r| r < 0.05) && (k == 0 || study.ratio[k - 1] >= 0.05));
    assert!((study.characterization_size_over_d().unwrap() - size).abs() < 1e-12);

    // Frictionless: nothing to characterise.
    let fz = forces(
        &pos,
        &pairs,
        &vec![1.0; pairs.len()],
        &vec![0.0; pairs.len()],
    );
    let z = couple_stress_size_study(
        &pos,
        &radii,
        &Contacts::new(&pairs, &points, &fz),
        &boundary,
        &SizeStudyParams::default(),
    )
    .unwrap();
    assert!(z.characterization_size.is_none());
    assert!(z.j_of_mean.iter().all(|&j| j < 1e-28));
}

#[test]
fn size_study_bad_input() {
    let pos = hex_lattice(10, 10, 1.0, 0.0, [0.5, 0.5]);
    let pairs = pairs_within(&pos, 1.001);
    let points = midpoints(&pos, &pairs);
    let radii = vec![0.5; pos.len()];
    let f = forces(
        &pos,
        &pairs,
        &vec![1.0; pairs.len()],
        &vec![0.1; pairs.len()],
    );
    let c = Contacts::new(&pairs, &points, &f);
    let b = Boundary::Box {
        min: [0.0, 0.0],
        max: [11.0, 10.0],
    };
    let p = SizeStudyParams::default();
    assert!(matches!(
        couple_stress_size_study(
            &pos,
            &radii,
            &c,
            &b,
            &SizeStudyParams {
                n_radii: 1,
                ..p.clone()
            }
        )
        .unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "n_radii",
            ..
        }
    ));
    // Runaway sizes are refused before anything is allocated.
    for (params, argument) in [
        (
            SizeStudyParams {
                n_radii: usize::MAX,
                ..p.clone()
            },
            "n_radii",
        ),
        (
            SizeStudyParams {
                n_centres: usize::MAX,
                ..p.clone()
            },
            "n_centres",
        ),
        (
            SizeStudyParams {
                n_radii: 10_000,
                n_centres: 100_000,
                ..p.clone()
            },
            "n_radii",
        ),
    ] {
        match couple_stress_size_study(&pos, &radii, &c, &b, &params).unwrap_err() {
            AnalysisError::InvalidParameter { argument: a, .. } => assert_eq!(a, argument),
            other => panic!("{other:?}"),
        }
    }
    assert!(matches!(
        couple_stress_size_study(
            &pos,
            &radii,
            &c,
            &b,
            &SizeStudyParams {
                threshold: 1.5,
                ..p.clone()
            }
        )
        .unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "threshold",
            ..
        }
    ));
    assert!(matches!(
        couple_stress_size_study(
            &pos,
            &radii,
            &c,
            &b,
            &SizeStudyParams {
                centres: Some(vec![[0.2, 0.2]]),
                ..p.clone()
            }
        )
        .unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "centres",
            ..
        }
    ));
    assert!(matches!(
        couple_stress_size_study(
            &pos,
            &radii,
            &c,
            &b,
            &SizeStudyParams {
                centres: Some(vec![]),
                ..p.clone()
            }
        )
        .unwrap_err(),
        AnalysisError::EmptyRegion {
            argument: "centres",
            ..
        }
    ));
    assert!(matches!(
        couple_stress_size_study(&pos, &radii[..5], &c, &b, &p).unwrap_err(),
        AnalysisError::LengthMismatch {
            argument: "radii",
            ..
        }
    ));
    // Only tangential forces: the specimen's mean stress is zero, so it must be given.
    let ft = forces(
        &pos,
        &pairs,
        &vec![0.0; pairs.len()],
        &vec![0.1; pairs.len()],
    );
    let ct = Contacts::new(&pairs, &points, &ft);
    assert!(matches!(
        couple_stress_size_study(&pos, &radii, &ct, &b, &p).unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "mean_stress",
            ..
        }
    ));
    assert!(
        couple_stress_size_study(
            &pos,
            &radii,
            &ct,
            &b,
            &SizeStudyParams {
                mean_stress: Some(1.0),
                ..p.clone()
            }
        )
        .is_ok()
    );
    assert!(matches!(
        region_couple_stress(
            &pos,
            &radii,
            &c,
            &Region::Circle {
                centre: [50.0, 50.0],
                radius: 1.0
            },
            1.0
        )
        .unwrap_err(),
        AnalysisError::EmptyRegion {
            argument: "region",
            ..
        }
    ));
}
