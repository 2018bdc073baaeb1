//! Love–Weber stress: particle-sum and contact-sum forms agree; in equilibrium it equals the wall-force stress.

mod common;

use common::*;
use hetero_analysis::{
    AnalysisError, Contacts, Region, SplitMix64, love_weber_contact_sum, love_weber_stress,
    particle_stress, wall_stress,
};

/// Random forces on a random contact network (not in equilibrium): the two forms are the
/// same sum regrouped, so they agree to rounding — relative 1e-12 of the largest
/// component (sums of ~1e3 terms of O(1) with cancellation).
#[test]
fn particle_sum_equals_contact_sum_for_any_forces() {
    let mut rng = SplitMix64::new(4);
    let pos = jitter(&hex_lattice(30, 30, 1.0, 0.3, [10.0, 20.0]), 0.05, 1);
    let pairs = pairs_within_fast(&pos, 1.2);
    let points: Vec<[f64; 2]> = pairs
        .iter()
        .map(|&[i, j]| {
            let t = rng.uniform(0.3, 0.7);
            [
                pos[i][0] + t * (pos[j][0] - pos[i][0]),
                pos[i][1] + t * (pos[j][1] - pos[i][1]),
            ]
        })
        .collect();
    let forces: Vec<[f64; 2]> = pairs
        .iter()
        .map(|_| [rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0)])
        .collect();
    let wp: Vec<usize> = (0..30).collect();
    let wpts: Vec<[f64; 2]> = wp.iter().map(|&p| [pos[p][0], pos[p][1] - 0.5]).collect();
    let wf: Vec<[f64; 2]> = wp
        .iter()
        .map(|_| [rng.uniform(-1.0, 1.0), rng.uniform(0.0, 3.0)])
        .collect();
    let c = Contacts::new(&pairs, &points, &forces).with_walls(&wp, &wpts, &wf);
    let area = 700.0;
    let a = love_weber_stress(&pos, &c, &Region::All { area }, 1.0).unwrap();
    let b = love_weber_contact_sum(&pos, &c, area, 1.0).unwrap();
    let scale = a
        .tensor
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()));
    assert!(scale > 1e-3);
    assert!(
        max_diff(a.tensor, b.tensor) < 1e-12 * scale.max(1.0),
        "{:?} vs {:?}",
        a.tensor,
        b.tensor
    );
    // Random tangential parts make the tensor non-symmetric.
    assert!(a.antisymmetric.abs() > 1e-6);
    // Particle stresses weighted by particle area sum to the same total.
    let radii = vec![0.5; pos.len()];
    let ps = particle_stress(&pos, &radii, &c, 2.0).unwrap();
    let ap = std::f64::consts::PI * 0.25 * 2.0;
    let mut tot = [[0.0; 2]; 2];
    for s in &ps {
        for i in 0..2 {
            for j in 0..2 {
                tot[i][j] += s[i][j] * ap / area;
            }
        }
    }
    assert!(max_diff(tot, a.tensor) < 1e-12 * scale.max(1.0));
}

/// An m x m square lattice of unit disks squeezed by four walls, horizontal contact force
/// `fx` and vertical `fy` on every line: every particle is in equilibrium, so the
/// Love–Weber stress equals the wall stress and the analytic `sigma_xx = -fx / d`,
/// `sigma_yy = -fy / d` (per unit thickness), symmetric. Tolerance 1e-12 relative.
#[test]
fn equilibrium_love_weber_equals_wall_stress() {
    let m = 12;
    let d = 0.01;
    let (fx, fy) = (30.0, 50.0);
    let pos = square_lattice(m, m, d, 0.0, [0.5 * d, 0.5 * d]);
    let pairs = pairs_within(&pos, 1.01 * d);
    let points = midpoints(&pos, &pairs);
    let forces: Vec<[f64; 2]> = pairs
        .iter()
        .map(|&[i, j]| {
            let n = unit(&pos, i, j);
            // Compressive: the force on i points away from j.
            [-fx * n[0], -fy * n[1]]
        })
        .collect();
    let (mut wp, mut wpts, mut wf) = (Vec::new(), Vec::new(), Vec::new());
    let side = m as f64 * d;
    for (p, x) in pos.iter().enumerate() {
        if x[0] < d {
            wp.push(p);
            wpts.push([0.0, x[1]]);
            wf.push([fx, 0.0]);
        }
        if x[0] > side - d {
            wp.push(p);
            wpts.push([side, x[1]]);
            wf.push([-fx, 0.0]);
        }
        if x[1] < d {
            wp.push(p);
            wpts.push([x[0], 0.0]);
            wf.push([0.0, fy]);
        }
        if x[1] > side - d {
            wp.push(p);
            wpts.push([x[0], side]);
            wf.push([0.0, -fy]);
        }
    }
    let c = Contacts::new(&pairs, &points, &forces).with_walls(&wp, &wpts, &wf);
    let area = side * side;
    let lw = love_weber_stress(&pos, &c, &Region::All { area }, 1.0).unwrap();
    let ws = wall_stress(&c, area, 1.0).unwrap();
    let want = [[-fx / d, 0.0], [0.0, -fy / d]];
    assert!(
        max_diff(lw.tensor, want) < 1e-12 * fy / d,
        "{:?}",
        lw.tensor
    );
    assert!(
        max_diff(ws.tensor, want) < 1e-12 * fy / d,
        "{:?}",
        ws.tensor
    );
    assert!(lw.antisymmetric.abs() < 1e-12 * fy / d);
    // Reported compression-positive: sigma_1 = fy/d along y, p and q.
    assert!(
        (lw.principal.sigma1 - fy / d).abs() < 1e-9 && (lw.principal.sigma3 - fx / d).abs() < 1e-9
    );
    assert!((lw.principal.angle1 - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((lw.p() - 0.5 * (fx + fy) / d).abs() < 1e-9 && (lw.q() - (fy - fx) / d).abs() < 1e-9);
    // A sub-region whose area is exactly the d x d cells of the 6 x 6 particles inside it
    // has the same stress: the field is uniform.
    let inner = Region::Rect {
        min: [3.0 * d, 3.0 * d],
        max: [9.0 * d, 9.0 * d],
    };
    let sub = love_weber_stress(&pos, &c, &inner, 1.0).unwrap();
    assert_eq!(sub.n_particles, 36);
    assert!(max_diff(sub.tensor, want) < 1e-12 * fy / d);
    // Breaking equilibrium at one wall contact separates the two.
    let mut wf2 = wf.clone();
    wf2[0][0] *= 2.0;
    let c2 = Contacts::new(&pairs, &points, &forces).with_walls(&wp, &wpts, &wf2);
    let lw2 = love_weber_stress(&pos, &c2, &Region::All { area }, 1.0).unwrap();
    let ws2 = wall_stress(&c2, area, 1.0).unwrap();
    assert!(max_diff(lw2.tensor, ws2.tensor) > 1e-3 * fx / d);
}

#[test]
fn stress_bad_input() {
    let pos = [[0.0, 0.0], [1.0, 0.0]];
    let pairs = [[0, 1]];
    let pts = [[0.5, 0.0]];
    let f = [[-1.0, 0.0]];
    let c = Contacts::new(&pairs, &pts, &f);
    assert!(matches!(
        love_weber_stress(&pos[..1], &c, &Region::All { area: 1.0 }, 1.0).unwrap_err(),
        AnalysisError::IndexOutOfRange {
            argument: "pairs",
            index: 0,
            value: 1,
            len: 1
        }
    ));
    assert!(matches!(
        love_weber_stress(&pos, &c, &Region::All { area: 0.0 }, 1.0).unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "region",
            ..
        }
    ));
    assert!(matches!(
        love_weber_contact_sum(&pos, &c, -2.0, 1.0).unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "area",
            ..
        }
    ));
    assert!(matches!(
        love_weber_stress(
            &[[0.0, f64::NAN], [1.0, 0.0]],
            &c,
            &Region::All { area: 1.0 },
            1.0
        )
        .unwrap_err(),
        AnalysisError::NonFinite {
            argument: "positions",
            index: 0
        }
    ));
    assert!(matches!(
        wall_stress(&c, 1.0, 1.0).unwrap_err(),
        AnalysisError::EmptyRegion {
            argument: "wall_particles",
            ..
        }
    ));
    assert!(matches!(
        particle_stress(&pos, &[1.0], &c, 1.0).unwrap_err(),
        AnalysisError::LengthMismatch {
            argument: "radii",
            ..
        }
    ));
}
