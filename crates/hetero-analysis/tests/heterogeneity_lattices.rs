//! Heterogeneous degrees on lattices (exact zeros), a hand shell, and against a brute-force reference.

mod common;

use common::*;
use hetero_analysis::{
    AnalysisError, Boundary, HeterogeneityParams, Wall, contact_neighbors, delaunay_neighbors,
    heterogeneity, heterogeneity_with_neighbors, histogram,
};

/// The four edge lines of a lattice spanning `[0, w] x [0, h]` in its own frame, rotated by
/// `angle` and shifted by `offset`: the walls the lattice would be built against.
fn lattice_walls(w: f64, h: f64, angle: f64, offset: [f64; 2]) -> Boundary {
    let (c, s) = (angle.cos(), angle.sin());
    let map = |x: f64, y: f64| [offset[0] + c * x - s * y, offset[1] + s * x + c * y];
    let (ex, ey) = ([c, s], [-s, c]);
    Boundary::Walls(vec![
        Wall {
            point: map(0.0, 0.0),
            normal: ex,
        },
        Wall {
            point: map(w, 0.0),
            normal: ex,
        },
        Wall {
            point: map(0.0, 0.0),
            normal: ey,
        },
        Wall {
            point: map(0.0, h),
            normal: ey,
        },
    ])
}

/// Interior particles of a hexagonal lattice: 0 within 1e-12 for any input order (which
/// changes how ties among the six equidistant neighbours are broken) and any rotation.
/// Rounding of the lattice coordinates (~1e-16 of their magnitude, here ~1, against a
/// spacing of 0.01) leaves `H` of order 1e-13 at most.
#[test]
fn hexagonal_lattice_is_zero_for_any_tie_order_and_rotation() {
    let a = 0.01;
    for (k, angle_deg) in [0.0f64, 7.3, 30.0, 45.0, 90.0, 173.0]
        .into_iter()
        .enumerate()
    {
        let angle = angle_deg.to_radians();
        let offset = [1.0, -2.0];
        let base = hex_lattice(30, 30, a, angle, offset);
        for seed in 0..3u64 {
            let perm = permutation(base.len(), seed + 10 * k as u64);
            let pos: Vec<[f64; 2]> = perm.iter().map(|&i| base[i]).collect();
            let radii = vec![0.5 * a; pos.len()];
            // Walls along the lattice edges: margin 2 d excludes the sites whose shells
            // the edge cuts.
            let b = lattice_walls(29.5 * a, 29.0 * a * 3f64.sqrt() / 2.0, angle, offset);
            let h = heterogeneity(&pos, &radii, &b, &HeterogeneityParams::default()).unwrap();
            assert!(
                h.n_included > 300,
                "angle {angle_deg}: {} included",
                h.n_included
            );
            for i in 0..pos.len() {
                if h.included(i) {
                    assert!(
                        h.h_r[i].abs() < 1e-12,
                        "angle {angle_deg} seed {seed} h_r {}",
                        h.h_r[i]
                    );
                    assert!(
                        h.h_t[i].abs() < 1e-12,
                        "angle {angle_deg} seed {seed} h_t {}",
                        h.h_t[i]
                    );
                }
            }
            assert!(h.mean_h_r < 1e-12 && h.mean_h_t < 1e-12);
            // Without walls the edge particles count: their truncated shells are not zero.
            let free = heterogeneity(
                &pos,
                &radii,
                &Boundary::None,
                &HeterogeneityParams::default(),
            )
            .unwrap();
            assert!(free.mean_h_r > 1e-3 && free.n_included == pos.len());
        }
    }
}

fn bbox(p: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for q in p {
        for k in 0..2 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    (lo, hi)
}

#[test]
fn square_lattice_with_four_neighbours_is_zero() {
    for angle in [0.0f64, 0.4, 1.0] {
        let pos = square_lattice(25, 25, 1.0, angle, [3.0, 4.0]);
        let radii = vec![0.5; pos.len()];
        let walls = lattice_walls(24.0, 24.0, angle, [3.0, 4.0]);
        let p = HeterogeneityParams {
            n_neighbors: 4,
            ..Default::default()
        };
        let h = heterogeneity(&pos, &radii, &walls, &p).unwrap();
        assert!(h.n_included > 200);
        assert!(
            h.mean_h_r < 1e-12 && h.mean_h_t < 1e-12,
            "{} {}",
            h.mean_h_r,
            h.mean_h_t
        );
        // With six neighbours the square lattice is heterogeneous: 4 at a, 2 of 4 at
        // sqrt(2) a. r: mean (4 + 2 sqrt 2)/6, and H(r) follows by hand.
        let h6 = heterogeneity(&pos, &radii, &walls, &HeterogeneityParams::default()).unwrap();
        let s2 = 2f64.sqrt();
        let m = (4.0 + 2.0 * s2) / 6.0;
        let want = (4.0 * (m - 1.0) + 2.0 * (s2 - m)) / m;
        assert!(
            (h6.mean_h_r - want).abs() < 1e-12,
            "{} vs {want}",
            h6.mean_h_r
        );
    }
}

/// Contact and Delaunay neighbour sets of a hexagonal lattice are the six nearest too.
#[test]
fn contact_and_delaunay_sets_on_hexagonal_lattice() {
    let pos = hex_lattice(20, 20, 1.0, 0.2, [0.0, 0.0]);
    let radii = vec![0.5; pos.len()];
    let b = lattice_walls(19.5, 19.0 * 3f64.sqrt() / 2.0, 0.2, [0.0, 0.0]);
    let pairs = pairs_within(&pos, 1.001);
    let cn = contact_neighbors(pos.len(), &pairs).unwrap();
    let h = heterogeneity_with_neighbors(&pos, &radii, &cn, &b, 2.0).unwrap();
    assert!(h.mean_h_r < 1e-12 && h.mean_h_t < 1e-12);
    let dn = delaunay_neighbors(&pos).unwrap();
    let h = heterogeneity_with_neighbors(&pos, &radii, &dn, &b, 2.0).unwrap();
    assert!(h.mean_h_r < 1e-12 && h.mean_h_t < 1e-12);
    // A particle with two contacts is flagged incomplete and left out, not averaged as NaN.
    let short = contact_neighbors(pos.len(), &pairs[..2]).unwrap();
    let r = heterogeneity_with_neighbors(&pos, &radii, &short, &Boundary::None, 2.0);
    assert!(matches!(
        r,
        Err(AnalysisError::EmptyRegion {
            argument: "margin_diameters",
            ..
        })
    ));
}

/// Random points: the k nearest by brute force (sorted by distance, then index) and `H`
/// computed independently here give the same neighbours and the same values to 1e-12
/// (both are sums of a few O(1) terms; different summation order changes the last bits).
#[test]
fn random_points_match_brute_force_reference() {
    let mut rng = hetero_analysis::SplitMix64::new(99);
    let pos: Vec<[f64; 2]> = (0..800)
        .map(|_| [rng.uniform(0.0, 2.0), rng.uniform(0.0, 1.0)])
        .collect();
    let radii = vec![0.01; pos.len()];
    for n in [3usize, 6, 9] {
        let params = HeterogeneityParams {
            n_neighbors: n,
            margin_diameters: 0.0,
        };
        let h = heterogeneity(&pos, &radii, &Boundary::None, &params).unwrap();
        let nb = hetero_analysis::k_nearest(&pos, n).unwrap();
        // The generic neighbour-set path gives the fused k-nearest path's values exactly.
        let g = heterogeneity_with_neighbors(&pos, &radii, &nb, &Boundary::None, 0.0).unwrap();
        assert_eq!(g, h);
        for p in 0..pos.len() {
            let mut all: Vec<(f64, usize)> = (0..pos.len())
                .filter(|&j| j != p)
                .map(|j| {
                    (
                        (pos[j][0] - pos[p][0]).powi(2) + (pos[j][1] - pos[p][1]).powi(2),
                        j,
                    )
                })
                .collect();
            all.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            let ids: Vec<usize> = all[..n].iter().map(|x| x.1).collect();
            assert_eq!(nb.of(p), ids.as_slice());
            let r: Vec<f64> = ids
                .iter()
                .map(|&j| {
                    ((pos[j][0] - pos[p][0]).powi(2) + (pos[j][1] - pos[p][1]).powi(2)).sqrt()
                })
                .collect();
            let mut ang: Vec<f64> = ids
                .iter()
                .map(|&j| (pos[j][1] - pos[p][1]).atan2(pos[j][0] - pos[p][0]))
                .collect();
            ang.sort_by(f64::total_cmp);
            let mut th: Vec<f64> = ang.windows(2).map(|w| w[1] - w[0]).collect();
            th.push(std::f64::consts::TAU + ang[0] - ang[n - 1]);
            assert!((th.iter().sum::<f64>() - std::f64::consts::TAU).abs() < 1e-12);
            let hh = |x: &[f64]| {
                let m = x.iter().sum::<f64>() / x.len() as f64;
                x.iter().map(|v| ((v - m) / m).powi(2).sqrt()).sum::<f64>()
            };
            assert!((h.h_r[p] - hh(&r)).abs() < 1e-12, "n={n} p={p}");
            assert!((h.h_t[p] - hh(&th)).abs() < 1e-12, "n={n} p={p}");
        }
        let hist = histogram(&h.h_r, Some(&h.included_mask()), 20, None).unwrap();
        assert_eq!(hist.counts.iter().sum::<usize>(), pos.len());
    }
}

#[test]
fn bad_input_names_the_argument() {
    let pos = hex_lattice(5, 5, 1.0, 0.0, [0.0, 0.0]);
    let radii = vec![0.5; pos.len()];
    let p = HeterogeneityParams::default();
    let e = heterogeneity(&pos, &radii[..3], &Boundary::None, &p).unwrap_err();
    assert!(matches!(
        e,
        AnalysisError::LengthMismatch {
            argument: "radii",
            found: 3,
            expected: 25,
            ..
        }
    ));
    let mut bad = pos.clone();
    bad[7][1] = f64::NAN;
    assert_eq!(
        heterogeneity(&bad, &radii, &Boundary::None, &p).unwrap_err(),
        AnalysisError::NonFinite {
            argument: "positions",
            index: 7
        }
    );
    bad[7][1] = f64::NEG_INFINITY;
    assert_eq!(
        heterogeneity(&bad, &radii, &Boundary::None, &p).unwrap_err(),
        AnalysisError::NonFinite {
            argument: "positions",
            index: 7
        }
    );
    let mut r0 = radii.clone();
    r0[4] = 0.0;
    assert!(matches!(
        heterogeneity(&pos, &r0, &Boundary::None, &p).unwrap_err(),
        AnalysisError::NonPositive {
            argument: "radii",
            index: 4,
            ..
        }
    ));
    r0[4] = -1.0;
    assert!(matches!(
        heterogeneity(&pos, &r0, &Boundary::None, &p).unwrap_err(),
        AnalysisError::NonPositive {
            argument: "radii",
            index: 4,
            ..
        }
    ));
    let few = &pos[..6];
    assert_eq!(
        heterogeneity(few, &radii[..6], &Boundary::None, &p).unwrap_err(),
        AnalysisError::TooFewPoints {
            argument: "n_neighbors",
            k: 6,
            n: 6
        }
    );
    assert!(matches!(
        heterogeneity(
            &pos,
            &radii,
            &Boundary::None,
            &HeterogeneityParams {
                n_neighbors: 2,
                ..p
            }
        )
        .unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "n_neighbors",
            ..
        }
    ));
    let mut dup = pos.clone();
    dup[20] = dup[3];
    assert_eq!(
        heterogeneity(&dup, &radii, &Boundary::None, &p).unwrap_err(),
        AnalysisError::DuplicatePoint {
            argument: "positions",
            first: 3,
            second: 20
        }
    );
    // Every particle within the margin of the walls: an empty region, not a NaN mean.
    let (lo, hi) = bbox(&pos);
    assert!(matches!(
        heterogeneity(&pos, &radii, &Boundary::Box { min: lo, max: hi }, &p).unwrap_err(),
        AnalysisError::EmptyRegion {
            argument: "margin_diameters",
            ..
        }
    ));
    assert!(matches!(
        heterogeneity(
            &pos,
            &radii,
            &Boundary::None,
            &HeterogeneityParams {
                margin_diameters: f64::NAN,
                ..p
            }
        )
        .unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "margin_diameters",
            ..
        }
    ));
}

/// The neighbour-set path refuses what the k-nearest path refuses: coincident points (a
/// neighbour on its centre has no polar angle, so `h_t` would be arbitrary) and, in
/// addition, a row naming the same neighbour twice (a zero angle gap that is not in the
/// packing). Before this check both went through and gave finite, wrong values.
#[test]
fn neighbour_sets_refuse_coincident_points_and_repeated_neighbours() {
    let pos = hex_lattice(6, 6, 1.0, 0.0, [0.0, 0.0]);
    let radii = vec![0.5; pos.len()];
    let pairs = pairs_within(&pos, 1.001);
    let cn = contact_neighbors(pos.len(), &pairs).unwrap();
    assert!(heterogeneity_with_neighbors(&pos, &radii, &cn, &Boundary::None, 0.0).is_ok());
    // Particle 20 moved onto its contact neighbour 14: the contact rows still hold six.
    let mut dup = pos.clone();
    dup[20] = dup[14];
    assert_eq!(
        heterogeneity_with_neighbors(&dup, &radii, &cn, &Boundary::None, 0.0).unwrap_err(),
        AnalysisError::DuplicatePoint {
            argument: "positions",
            first: 14,
            second: 20
        }
    );
    // Row 14 with neighbour 15 listed twice.
    let mut lists: Vec<Vec<usize>> = (0..pos.len()).map(|i| cn.of(i).to_vec()).collect();
    assert!(lists[14].contains(&15));
    lists[14].push(15);
    let rep = hetero_analysis::Neighborhoods::from_lists(&lists).unwrap();
    assert!(matches!(
        heterogeneity_with_neighbors(&pos, &radii, &rep, &Boundary::None, 0.0).unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "neighbors",
            ..
        }
    ));
}
