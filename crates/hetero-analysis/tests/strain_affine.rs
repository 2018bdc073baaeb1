//! Particle strain: affine maps recovered exactly, degenerate shells flagged, increments.

mod common;

use common::*;
use hetero_analysis::{
    AnalysisError, Neighborhoods, StrainParams, incremental_strain, k_nearest, particle_strain,
};

/// A named affine map `x = F X + t`.
type Case = (&'static str, [[f64; 2]; 2], [f64; 2]);

fn apply(f: [[f64; 2]; 2], t: [f64; 2], x: &[[f64; 2]]) -> Vec<[f64; 2]> {
    x.iter()
        .map(|p| {
            [
                f[0][0] * p[0] + f[0][1] * p[1] + t[0],
                f[1][0] * p[0] + f[1][1] * p[1] + t[1],
            ]
        })
        .collect()
}

/// For `x = F X + t` every particle's fit returns `F` exactly up to rounding: the normal
/// equations are solved in closed form from sums of O(d^2) products, so the error is a
/// few ulps of `|F|` — 1e-12 leaves a margin of ~1e3 over the observed ~1e-15.
/// `D2min` is a sum of squared residuals of size ~1e-16 d, so ~1e-32 d^2; we require
/// below 1e-24 d^2.
#[test]
fn affine_maps_are_recovered_exactly() {
    let d = 0.01;
    let reference = jitter(&hex_lattice(40, 40, d, 0.1, [0.2, 0.3]), 0.15 * d, 5);
    let nb = k_nearest(&reference, 6).unwrap();
    let th: f64 = 0.35;
    let rot = [[th.cos(), -th.sin()], [th.sin(), th.cos()]];
    let cases: [Case; 6] = [
        (
            "identity+translation",
            [[1.0, 0.0], [0.0, 1.0]],
            [0.3, -1.7],
        ),
        ("stretch", [[1.05, 0.0], [0.0, 0.97]], [0.0, 0.0]),
        ("simple shear", [[1.0, 0.08], [0.0, 1.0]], [0.0, 0.0]),
        ("rotation", rot, [0.0, 0.0]),
        ("general", [[1.2, -0.3], [0.15, 0.8]], [5.0, 2.0]),
        (
            "large rotation+stretch",
            [[0.0, -1.1], [0.9, 0.0]],
            [1.0, 1.0],
        ),
    ];
    for (name, f, t) in cases {
        let current = apply(f, t, &reference);
        let s = particle_strain(&reference, &current, &nb, &StrainParams::default()).unwrap();
        let e_small = [
            [f[0][0] - 1.0, 0.5 * (f[0][1] + f[1][0])],
            [0.5 * (f[0][1] + f[1][0]), f[1][1] - 1.0],
        ];
        let c00 = f[0][0] * f[0][0] + f[1][0] * f[1][0];
        let c01 = f[0][0] * f[0][1] + f[1][0] * f[1][1];
        let c11 = f[0][1] * f[0][1] + f[1][1] * f[1][1];
        let gl = [
            [0.5 * (c00 - 1.0), 0.5 * c01],
            [0.5 * c01, 0.5 * (c11 - 1.0)],
        ];
        let rot_angle = (f[1][0] - f[0][1]).atan2(f[0][0] + f[1][1]);
        let shear = 2.0 * (0.5 * (e_small[0][0] - e_small[1][1])).hypot(e_small[0][1]);
        for p in 0..reference.len() {
            assert!(!s.degenerate[p]);
            assert!(
                max_diff(s.deformation_gradient[p], f) < 1e-12,
                "{name} F at {p}: {:?}",
                s.deformation_gradient[p]
            );
            assert!(max_diff(s.small_strain[p], e_small) < 1e-12, "{name}");
            assert!(max_diff(s.green_lagrange[p], gl) < 1e-12, "{name}");
            assert!((s.rotation[p] - rot_angle).abs() < 1e-12, "{name}");
            assert!((s.volumetric[p] - (e_small[0][0] + e_small[1][1])).abs() < 1e-12);
            assert!((s.max_shear[p] - shear).abs() < 1e-12, "{name}");
            assert!(s.d2min[p] < 1e-24 * d * d, "{name} D2min {}", s.d2min[p]);
        }
    }
    // A rotation has no strain in Green–Lagrange and a rotation angle of exactly th.
    let s = particle_strain(
        &reference,
        &apply(rot, [0.0; 2], &reference),
        &nb,
        &StrainParams::default(),
    )
    .unwrap();
    assert!((s.rotation[17] - th).abs() < 1e-12);
    // A non-affine perturbation gives a positive D2min: the test can fail.
    let noisy = jitter(&reference, 0.01 * d, 8);
    let s = particle_strain(&reference, &noisy, &nb, &StrainParams::default()).unwrap();
    assert!(s.d2min.iter().all(|&v| v > 1e-10 * d * d));
}

/// Collinear neighbours: NaN in every field plus the flag, and the other particles unaffected.
#[test]
fn collinear_neighbourhood_gives_nan_and_flag() {
    let mut reference: Vec<[f64; 2]> = (0..10).map(|i| [i as f64, 0.0]).collect();
    reference.extend([[0.0, 5.0], [1.0, 5.0], [0.0, 6.0]]);
    // Particle 3's neighbours 2 and 4 are on its line; particle 10's two neighbours are not.
    let nb = Neighborhoods::from_lists(&[
        vec![1, 2],
        vec![0, 2],
        vec![1, 3],
        vec![2, 4, 5],
        vec![3, 5],
        vec![4, 6],
        vec![5, 7],
        vec![6, 8],
        vec![7, 9],
        vec![8],
        vec![11, 12],
        vec![10, 12],
        vec![10, 11],
    ])
    .unwrap();
    let current: Vec<[f64; 2]> = reference.iter().map(|p| [1.1 * p[0], 0.9 * p[1]]).collect();
    let s = particle_strain(&reference, &current, &nb, &StrainParams::default()).unwrap();
    for p in 0..10 {
        assert!(s.degenerate[p], "{p}");
        assert!(
            s.max_shear[p].is_nan()
                && s.d2min[p].is_nan()
                && s.deformation_gradient[p][0][0].is_nan()
        );
        assert!(
            s.green_lagrange[p][1][1].is_nan()
                && s.rotation[p].is_nan()
                && s.volumetric[p].is_nan()
        );
    }
    for p in 10..13 {
        assert!(!s.degenerate[p]);
        assert!(max_diff(s.deformation_gradient[p], [[1.1, 0.0], [0.0, 0.9]]) < 1e-14);
    }
}

/// Increments compose: the strain of each increment of a two-step affine path is the
/// step's own map (neighbours re-chosen in each step's reference).
#[test]
fn incremental_strain_between_snapshots() {
    let x0 = jitter(&hex_lattice(20, 20, 1.0, 0.0, [0.0, 0.0]), 0.1, 2);
    let f1 = [[1.02, 0.01], [0.0, 0.99]];
    let f2 = [[1.0, -0.03], [0.02, 1.01]];
    let x1 = apply(f1, [0.1, 0.0], &x0);
    let x2 = apply(f2, [0.0, -0.2], &x1);
    let inc = incremental_strain(&[&x0, &x1, &x2], 6, &StrainParams::default()).unwrap();
    assert_eq!(inc.len(), 2);
    for p in 0..x0.len() {
        assert!(max_diff(inc[0].deformation_gradient[p], f1) < 1e-12);
        assert!(max_diff(inc[1].deformation_gradient[p], f2) < 1e-12);
    }
}

#[test]
fn strain_bad_input() {
    let x = hex_lattice(5, 5, 1.0, 0.0, [0.0, 0.0]);
    let nb = k_nearest(&x, 6).unwrap();
    let p = StrainParams::default();
    assert!(matches!(
        particle_strain(&x, &x[..20], &nb, &p).unwrap_err(),
        AnalysisError::LengthMismatch {
            argument: "current",
            found: 20,
            expected: 25,
            ..
        }
    ));
    let mut bad = x.clone();
    bad[11][0] = f64::INFINITY;
    assert_eq!(
        particle_strain(&x, &bad, &nb, &p).unwrap_err(),
        AnalysisError::NonFinite {
            argument: "current",
            index: 11
        }
    );
    assert_eq!(
        particle_strain(&bad, &x, &nb, &p).unwrap_err(),
        AnalysisError::NonFinite {
            argument: "reference",
            index: 11
        }
    );
    let small = k_nearest(&x[..10], 3).unwrap();
    assert!(matches!(
        particle_strain(&x, &x, &small, &p).unwrap_err(),
        AnalysisError::LengthMismatch {
            argument: "neighbors",
            ..
        }
    ));
    assert!(matches!(
        particle_strain(
            &x,
            &x,
            &nb,
            &StrainParams {
                degeneracy_tolerance: -1.0
            }
        )
        .unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "degeneracy_tolerance",
            ..
        }
    ));
    assert!(matches!(
        incremental_strain(&[&x], 6, &p).unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "snapshots",
            ..
        }
    ));
    assert!(matches!(
        incremental_strain(&[&x, &x], 25, &p).unwrap_err(),
        AnalysisError::TooFewPoints {
            argument: "n_neighbors",
            k: 25,
            n: 25
        }
    ));
    assert!(matches!(
        incremental_strain(&[&x, &x[..3]], 6, &p).unwrap_err(),
        AnalysisError::LengthMismatch {
            argument: "snapshots",
            ..
        }
    ));
}
