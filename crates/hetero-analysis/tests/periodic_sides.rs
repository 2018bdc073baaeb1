//! Contact- and neighbour-based analyses across periodic sides (the issue "contact-based
//! analyses across periodic sides"): two disks overlapping by 1 mm across
//! `periodic_x = (0, 0.1)` gave a Love–Weber σxx of the wrong sign and ten times too large
//! (the branch vector of the particle whose contact point lay near the other's image was
//! taken across the whole box). With a [`PeriodicBox`] every branch vector is a minimum
//! image and neighbours are found across the sides; results are then unchanged by a
//! periodic translation of the packing, and the same as for the pair inside the box.
//!
//! Tolerances: a periodic translation moves coordinates of up to 0.2 m by an amount that
//! is not a float multiple of them, so each wrapped coordinate carries about
//! `eps * 0.2 m ~ 4e-17 m` of rounding; on branch vectors of ~5e-3 m that is ~1e-14
//! relative, and sums of a few hundred such terms stay well below the 1e-12 (relative
//! to the largest entry) asserted.

mod common;

use common::*;
use hetero_analysis::{
    AnalysisError, Boundary, Contacts, ForceChainParams, HeterogeneityParams, PeriodicBox, Region,
    SizeStudyParams, SplitMix64, StrainParams, couple_stress_size_study, delaunay_neighbors,
    delaunay_neighbors_periodic, force_chains, heterogeneity, heterogeneity_periodic,
    heterogeneity_with_neighbors_periodic, incremental_strain_periodic, k_nearest_periodic,
    love_weber_contact_sum, love_weber_stress, particle_couple_stress, particle_strain,
    particle_strain_periodic, particle_stress, region_couple_stress,
};

/// Hertz force of SPEC Eq. 2 for two disks of radius 5 mm overlapping by 1 mm, N.
fn hertz(overlap: f64) -> f64 {
    let r_star: f64 = 0.005 * 0.005 / 0.01;
    5e9 * r_star.sqrt() * overlap.powf(1.5)
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

/// The issue's case: disks of radius 5 mm overlapping by 1 mm, once inside the box and once
/// translated by half the box so that they touch across the periodic side x = 0 / 0.1. The
/// contact point is given near particle 0, as the engine reports it
/// (`dem_core::Contact::point`), and also as its image near particle 1.
#[test]
fn issue_pair_across_a_periodic_side_equals_the_pair_inside() {
    let (r, overlap) = (0.005, 1e-3);
    let f = hertz(overlap);
    let l = r - 0.5 * overlap;
    let periodic = PeriodicBox::new(Some([0.0, 0.1]), None).unwrap();
    let area = 0.1 * 0.1;
    let all = Region::All { area };
    let pairs = [[0, 1]];
    // Force on 0 from 1: 0 is on the left, pushed to -x; a tangential part for the couple
    // stress.
    let force = [[-f, 0.2 * f]];
    let inside = [[0.05 - l, 0.05], [0.05 + l, 0.05]];
    let c_in = Contacts::new(&pairs, &[[0.05, 0.05]], &force);
    // Translated by -0.05 and wrapped: 0 sits at 0.1 - l and touches 1's image at 0.1 + l.
    let across = [[0.1 - l, 0.05], [l, 0.05]];
    let near_0 = [[0.1, 0.05]];
    let near_1 = [[0.0, 0.05]];

    let want = love_weber_stress(&inside, &c_in, &all, 1.0).unwrap();
    // sigma_xx = -(2 l f) / A, tension-positive: the pair is in compression.
    let scale = 2.0 * l * f / area;
    assert!(rel(want.tensor[0][0], -scale, scale) < 1e-12);
    let radii = [r, r];
    let ps_in = particle_stress(&inside, &radii, &c_in, 1.0).unwrap();
    let mu_in = particle_couple_stress(&inside, &radii, &c_in, 1.0).unwrap();
    for point in [&near_0, &near_1] {
        let c = Contacts::new(&pairs, point, &force).with_periodic(periodic);
        let got = love_weber_stress(&across, &c, &all, 1.0).unwrap();
        assert!(
            max_diff(got.tensor, want.tensor) < 1e-12 * scale,
            "{got:?} against {want:?}"
        );
        // The contact-sum form, particle stresses and couple stresses agree too.
        let cs = love_weber_contact_sum(&across, &c, area, 1.0).unwrap();
        assert!(max_diff(cs.tensor, want.tensor) < 1e-12 * scale);
        let ps = particle_stress(&across, &radii, &c, 1.0).unwrap();
        let mu = particle_couple_stress(&across, &radii, &c, 1.0).unwrap();
        for p in 0..2 {
            assert!(max_diff(ps[p], ps_in[p]) < 1e-12 * ps_in[p][0][0].abs());
            assert!(mu_in[p][0].abs() > 0.0);
            assert!(rel(mu[p][0], mu_in[p][0], mu_in[p][0].abs()) < 1e-12);
        }
        // The region follows the wrap: a rectangle around the side holds both particles.
        let rect = Region::Rect {
            min: [-0.01, 0.04],
            max: [0.01, 0.06],
        };
        let s = love_weber_stress(&across, &c, &rect, 1.0).unwrap();
        assert_eq!(s.n_particles, 2);
        assert!(
            rel(
                s.tensor[0][0] * rect.area(),
                want.tensor[0][0] * area,
                scale * area
            ) < 1e-12
        );
    }
    // Without the box, particle 1's arm to the point spans the box (the issue's numbers,
    // compression-positive after one engine step: +7,136 Pa inside, -71,921 Pa across).
    let open = Contacts::new(&pairs, &near_0, &force);
    let wrong = love_weber_stress(&across, &open, &all, 1.0).unwrap();
    assert!(rel(wrong.tensor[0][0], (0.1 - 2.0 * l) * f / area, scale) < 1e-12);
    assert!(wrong.tensor[0][0] / want.tensor[0][0] < -10.0);
    // A region wider than the box along the periodic axis would count particles twice.
    let c = Contacts::new(&pairs, &near_0, &force).with_periodic(periodic);
    assert!(matches!(
        love_weber_stress(
            &across,
            &c,
            &Region::Rect {
                min: [-0.1, 0.0],
                max: [0.05, 0.1]
            },
            1.0
        ),
        Err(AnalysisError::InvalidParameter {
            argument: "region",
            ..
        })
    ));
}

#[test]
fn invalid_periodic_boxes_are_refused_by_name() {
    let pairs = [[0, 1]];
    let pts = [[0.0, 0.0]];
    let f = [[1.0, 0.0]];
    let pos = [[0.0, 0.0], [1.0, 0.0]];
    for bad in [
        PeriodicBox {
            x: Some([0.1, 0.0]),
            y: None,
        },
        PeriodicBox {
            x: None,
            y: Some([0.0, f64::INFINITY]),
        },
    ] {
        let c = Contacts::new(&pairs, &pts, &f).with_periodic(bad);
        assert!(matches!(
            love_weber_stress(&pos, &c, &Region::All { area: 1.0 }, 1.0),
            Err(AnalysisError::InvalidParameter {
                argument: "periodic",
                ..
            })
        ));
        assert!(matches!(
            k_nearest_periodic(&pos, 1, &bad),
            Err(AnalysisError::InvalidParameter {
                argument: "periodic",
                ..
            })
        ));
        assert!(matches!(
            particle_strain_periodic(
                &pos,
                &pos,
                &k_nearest_periodic(&pos, 1, &PeriodicBox::default()).unwrap(),
                &StrainParams::default(),
                &PeriodicBox::default(),
                &bad
            ),
            Err(AnalysisError::InvalidParameter {
                argument: "current_box",
                ..
            })
        ));
    }
}

/// A jittered hexagonal packing periodic in x and y, its contacts (pairs closer than the
/// disk diameter, by minimum image) with anisotropic compressive normal forces (larger
/// along y, so force chains form) and random tangential forces, contact points near `i`.
struct Packing {
    periodic: PeriodicBox,
    len: [f64; 2],
    pos: Vec<[f64; 2]>,
    radii: Vec<f64>,
    pairs: Vec<[usize; 2]>,
    points: Vec<[f64; 2]>,
    forces: Vec<[f64; 2]>,
}

impl Packing {
    fn new(seed: u64) -> Self {
        Self::sized(16, seed)
    }

    /// `n` x `n` disks (n even, so the lattice is periodic).
    fn sized(n: usize, seed: u64) -> Self {
        let (nx, ny, a) = (n, n, 0.01);
        let len = [nx as f64 * a, ny as f64 * a * 3f64.sqrt() / 2.0];
        let periodic = PeriodicBox::new(Some([0.0, len[0]]), Some([0.0, len[1]])).unwrap();
        let pos: Vec<[f64; 2]> = jitter(
            &hex_lattice(nx, ny, a, 0.0, [0.25 * a, 0.2 * a]),
            0.03 * a,
            seed,
        )
        .into_iter()
        .map(|x| periodic.wrap(x))
        .collect();
        let r = 0.51 * a;
        let mut rng = SplitMix64::new(seed + 1);
        let (mut pairs, mut points, mut forces) = (vec![], vec![], vec![]);
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                let d = periodic.delta(pos[i], pos[j]);
                let dist = d[0].hypot(d[1]);
                if dist >= 2.0 * r {
                    continue;
                }
                let n = [d[0] / dist, d[1] / dist];
                let arm = r - 0.5 * (2.0 * r - dist);
                let fn_ = 1e3 * (1.0 + 3.0 * n[1] * n[1]) * rng.uniform(0.5, 1.5);
                let ft = rng.uniform(-0.3, 0.3) * fn_;
                pairs.push([i, j]);
                points.push([pos[i][0] + arm * n[0], pos[i][1] + arm * n[1]]);
                forces.push([-fn_ * n[0] - ft * n[1], -fn_ * n[1] + ft * n[0]]);
            }
        }
        Packing {
            periodic,
            len,
            radii: vec![r; pos.len()],
            pos,
            pairs,
            points,
            forces,
        }
    }

    /// The same packing translated by `shift` and wrapped into the box (the contact
    /// points too, so some now lie near the other particle's image).
    fn translated(&self, shift: [f64; 2]) -> Self {
        let mv = |x: &[f64; 2]| self.periodic.wrap([x[0] + shift[0], x[1] + shift[1]]);
        Packing {
            periodic: self.periodic,
            len: self.len,
            pos: self.pos.iter().map(mv).collect(),
            radii: self.radii.clone(),
            pairs: self.pairs.clone(),
            points: self.points.iter().map(mv).collect(),
            forces: self.forces.clone(),
        }
    }

    fn contacts(&self) -> Contacts<'_> {
        Contacts::new(&self.pairs, &self.points, &self.forces).with_periodic(self.periodic)
    }

    fn area(&self) -> f64 {
        self.len[0] * self.len[1]
    }
}

fn max_abs(m: [[f64; 2]; 2]) -> f64 {
    m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()))
}

#[test]
fn stresses_are_unchanged_by_a_periodic_translation() {
    let p = Packing::new(7);
    let shift = [0.37 * p.len[0], 0.61 * p.len[1]];
    let q = p.translated(shift);
    // Some pairs cross a side, and some translated points lie near the other's image.
    let crossing = p
        .pairs
        .iter()
        .filter(|&&[i, j]| (p.pos[i][0] - p.pos[j][0]).abs() > 0.5 * p.len[0])
        .count();
    assert!(crossing >= 8, "{crossing} pairs cross x");
    let all = Region::All { area: p.area() };
    let a = love_weber_stress(&p.pos, &p.contacts(), &all, 1.0).unwrap();
    let b = love_weber_stress(&q.pos, &q.contacts(), &all, 1.0).unwrap();
    let scale = max_abs(a.tensor);
    assert!(a.p() > 0.0, "compressed: p = {}", a.p());
    assert!(max_diff(a.tensor, b.tensor) < 1e-12 * scale);
    // The contact-sum form of the whole cell is the same number.
    let cs = love_weber_contact_sum(&q.pos, &q.contacts(), p.area(), 1.0).unwrap();
    assert!(max_diff(cs.tensor, a.tensor) < 1e-12 * scale);
    // Regions move with the packing, straddling sides after the move.
    for region in [
        Region::Rect {
            min: [0.3 * p.len[0], 0.2 * p.len[1]],
            max: [0.8 * p.len[0], 0.7 * p.len[1]],
        },
        Region::Circle {
            centre: [0.6 * p.len[0], 0.5 * p.len[1]],
            radius: 0.3 * p.len[0],
        },
    ] {
        let moved = match region {
            Region::Rect { min, max } => Region::Rect {
                min: [min[0] + shift[0], min[1] + shift[1]],
                max: [max[0] + shift[0], max[1] + shift[1]],
            },
            Region::Circle { centre, radius } => Region::Circle {
                centre: [centre[0] + shift[0], centre[1] + shift[1]],
                radius,
            },
            r => r,
        };
        let a = region_couple_stress(&p.pos, &p.radii, &p.contacts(), &region, 1.0).unwrap();
        let b = region_couple_stress(&q.pos, &q.radii, &q.contacts(), &moved, 1.0).unwrap();
        assert_eq!(a.stress.n_particles, b.stress.n_particles);
        assert!(a.stress.n_particles > 40);
        assert!(max_diff(a.stress.tensor, b.stress.tensor) < 1e-12 * max_abs(a.stress.tensor));
        let mu = a.mu[0].abs().max(a.mu[1].abs());
        assert!(mu > 0.0);
        assert!((a.mu[0] - b.mu[0]).abs().max((a.mu[1] - b.mu[1]).abs()) < 1e-12 * mu);
    }
    // Without the box the translated packing's stress is wrong.
    let open = Contacts::new(&q.pairs, &q.points, &q.forces);
    let wrong = love_weber_stress(&q.pos, &open, &all, 1.0).unwrap();
    assert!(max_diff(wrong.tensor, a.tensor) > 0.1 * scale);
}

#[test]
fn force_chains_are_unchanged_by_a_periodic_translation() {
    let p = Packing::new(11);
    let q = p.translated([0.52 * p.len[0], 0.33 * p.len[1]]);
    let params = ForceChainParams::default();
    let a = force_chains(&p.pos, &p.radii, &p.contacts(), &params).unwrap();
    let b = force_chains(&q.pos, &q.radii, &q.contacts(), &params).unwrap();
    assert!(a.chains.len() >= 5, "{} chains", a.chains.len());
    assert_eq!(a.candidate, b.candidate);
    assert_eq!(a.chain_of, b.chain_of);
    assert_eq!(a.fraction_in_chains, b.fraction_in_chains);
    // At least one chain runs across a side in the translated packing.
    let crosses = |pk: &Packing, ch: &[usize]| {
        ch.windows(2).any(|w| {
            let (x, y) = (pk.pos[w[0]], pk.pos[w[1]]);
            (x[0] - y[0]).abs() > 0.5 * pk.len[0] || (x[1] - y[1]).abs() > 0.5 * pk.len[1]
        })
    };
    assert!(b.chains.iter().any(|c| crosses(&q, &c.particles)));
    for (ca, cb) in a.chains.iter().zip(&b.chains) {
        assert_eq!(ca.particles, cb.particles);
        assert!(rel(ca.length, cb.length, ca.length) < 1e-12);
        // Orientations in [0, pi): near-horizontal chains could wrap at 0 / pi.
        let d = (ca.orientation - cb.orientation).abs();
        assert!(d.min(std::f64::consts::PI - d) < 1e-12);
        // A chain of k particles is at least k - 1 contacts of ~a long.
        assert!(ca.length > 0.009 * (ca.particles.len() - 1) as f64);
    }
    for (sa, sb) in a.major_stress.iter().zip(&b.major_stress) {
        assert!(rel(*sa, *sb, a.mean_major_stress) < 1e-12);
    }
}

#[test]
fn couple_stress_size_is_unchanged_by_a_periodic_translation() {
    let p = Packing::new(5);
    let shift = [0.71 * p.len[0], 0.18 * p.len[1]];
    let q = p.translated(shift);
    let mut rng = SplitMix64::new(3);
    let centres: Vec<[f64; 2]> = (0..12)
        .map(|_| [rng.uniform(0.0, p.len[0]), rng.uniform(0.0, p.len[1])])
        .collect();
    let moved: Vec<[f64; 2]> = centres
        .iter()
        .map(|c| p.periodic.wrap([c[0] + shift[0], c[1] + shift[1]]))
        .collect();
    let params = |c: Vec<[f64; 2]>| SizeStudyParams {
        n_radii: 12,
        centres: Some(c),
        ..Default::default()
    };
    let a = couple_stress_size_study(
        &p.pos,
        &p.radii,
        &p.contacts(),
        &Boundary::None,
        &params(centres),
    )
    .unwrap();
    let b = couple_stress_size_study(
        &q.pos,
        &q.radii,
        &q.contacts(),
        &Boundary::None,
        &params(moved),
    )
    .unwrap();
    // Circles reach half the shorter periodic length, across the sides.
    assert!(rel(a.radii[11], 0.5 * p.len[1], 1.0) < 1e-15);
    assert_eq!(a.radii, b.radii);
    assert!(rel(a.mean_stress, b.mean_stress, a.mean_stress) < 1e-12);
    assert!(a.j_of_mean[0] > 1e-8, "J(mu at d) = {}", a.j_of_mean[0]);
    // J(mu_R) is the square of a sum of signed couples that cancel as R grows (the
    // ratio falls to ~3e-3 here), which magnifies the rounding of the translation: the
    // largest relative difference measured is 1e-13; 1e-11 leaves room for that.
    for k in 0..12 {
        assert!(rel(a.j_of_mean[k], b.j_of_mean[k], a.j_of_mean[k]) < 1e-11);
        assert!(rel(a.mean_of_j[k], b.mean_of_j[k], a.mean_of_j[k]) < 1e-11);
    }
    assert_eq!(a.characterization_size, b.characterization_size);
}

/// Brute force: the k nearest by minimum-image distance, ties by index.
fn brute_periodic(points: &[[f64; 2]], k: usize, b: &PeriodicBox) -> Vec<Vec<usize>> {
    (0..points.len())
        .map(|p| {
            let mut v: Vec<(f64, usize)> = (0..points.len())
                .filter(|&j| j != p)
                .map(|j| {
                    let d = b.delta(points[p], points[j]);
                    (d[0] * d[0] + d[1] * d[1], j)
                })
                .collect();
            v.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            v.iter().take(k).map(|x| x.1).collect()
        })
        .collect()
}

#[test]
fn periodic_k_nearest_matches_brute_force() {
    let mut rng = SplitMix64::new(21);
    // Fully periodic, a strip periodic in y only, and points given outside the box.
    let full = PeriodicBox::new(Some([0.0, 2.0]), Some([-1.0, 0.0])).unwrap();
    let strip = PeriodicBox::new(None, Some([-1.0, 0.0])).unwrap();
    let pts: Vec<[f64; 2]> = (0..600)
        .map(|_| [rng.uniform(-2.0, 4.0), rng.uniform(-1.0, 0.0)])
        .collect();
    let pts_in: Vec<[f64; 2]> = pts.iter().map(|&x| full.wrap(x)).collect();
    for (b, p) in [(full, &pts), (full, &pts_in), (strip, &pts_in)] {
        for k in [1, 6, 12] {
            let nb = k_nearest_periodic(p, k, &b).unwrap();
            for (i, want) in brute_periodic(p, k, &b).iter().enumerate() {
                assert_eq!(nb.of(i), want.as_slice(), "k={k} particle {i} {b:?}");
            }
        }
    }
    // A point in a wide gap forces the cutoff to grow: still exact.
    let mut sparse = pts_in[..300].to_vec();
    sparse.retain(|x| x[0] > 0.4 && x[0] < 1.8);
    sparse.push([0.1, -0.5]);
    let nb = k_nearest_periodic(&sparse, 6, &full).unwrap();
    for (i, want) in brute_periodic(&sparse, 6, &full).iter().enumerate() {
        assert_eq!(nb.of(i), want.as_slice(), "sparse particle {i}");
    }
    // Too small a box for the shell, and points coincident through the side.
    assert!(matches!(
        k_nearest_periodic(
            &[
                [0.1, -0.5],
                [0.5, -0.5],
                [0.9, -0.5],
                [1.3, -0.5],
                [1.7, -0.5],
                [0.3, -0.1],
                [1.1, -0.1]
            ],
            6,
            &full
        ),
        Err(AnalysisError::InvalidParameter {
            argument: "periodic",
            ..
        })
    ));
    assert!(matches!(
        k_nearest_periodic(
            &[[0.5, -0.5], [1.0, -0.2], [2.5, -0.5], [1.3, -0.7]],
            1,
            &full
        ),
        Err(AnalysisError::DuplicatePoint {
            first: 0,
            second: 2,
            ..
        })
    ));
}

#[test]
fn periodic_delaunay_matches_the_centre_of_a_tiling() {
    let mut rng = SplitMix64::new(8);
    let b = PeriodicBox::new(Some([0.0, 1.0]), Some([0.0, 1.5])).unwrap();
    let pts: Vec<[f64; 2]> = (0..400)
        .map(|_| [rng.uniform(0.0, 1.0), rng.uniform(0.0, 1.5)])
        .collect();
    let nb = delaunay_neighbors_periodic(&pts, &b).unwrap();
    // The plain triangulation of the 3 x 3 tiling; the centre tile's stars are periodic
    // Delaunay stars (400 points are dense enough for their circles to stay in the tiling).
    let mut tiled = Vec::new();
    for sy in [-1.5, 0.0, 1.5] {
        for sx in [-1.0, 0.0, 1.0] {
            tiled.extend(pts.iter().map(|p| [p[0] + sx, p[1] + sy]));
        }
    }
    let all = delaunay_neighbors(&tiled).unwrap();
    let n = pts.len();
    for i in 0..n {
        let mut want: Vec<usize> = all.of(4 * n + i).iter().map(|&j| j % n).collect();
        want.sort_unstable();
        want.dedup();
        assert_eq!(nb.of(i), want.as_slice(), "particle {i}");
    }
    // A perfect periodic hexagonal lattice: six Delaunay neighbours each, h = 0 everywhere.
    let (nx, ny, a) = (12, 10, 1.0);
    let hb = PeriodicBox::new(
        Some([0.0, nx as f64 * a]),
        Some([0.0, ny as f64 * a * 3f64.sqrt() / 2.0]),
    )
    .unwrap();
    let hex = hex_lattice(nx, ny, a, 0.0, [0.0, 0.0]);
    let hn = delaunay_neighbors_periodic(&hex, &hb).unwrap();
    assert!((0..hex.len()).all(|i| hn.of(i).len() == 6));
    let h = heterogeneity_with_neighbors_periodic(
        &hex,
        &vec![0.5; hex.len()],
        &hn,
        &Boundary::None,
        2.0,
        &hb,
    )
    .unwrap();
    assert_eq!(h.n_included, hex.len());
    assert!(h.h_r.iter().chain(&h.h_t).all(|v| v.abs() < 1e-12));
    // A strip is refused by name.
    assert!(matches!(
        delaunay_neighbors_periodic(&pts, &PeriodicBox::new(Some([0.0, 1.0]), None).unwrap()),
        Err(AnalysisError::InvalidParameter {
            argument: "periodic",
            ..
        })
    ));
}

#[test]
fn heterogeneity_is_unchanged_by_a_periodic_translation_and_relabelling() {
    let p = Packing::new(3);
    let params = HeterogeneityParams::default();
    let h =
        heterogeneity_periodic(&p.pos, &p.radii, &Boundary::None, &params, &p.periodic).unwrap();
    // Every particle has a whole shell: none is near a wall.
    assert_eq!(h.n_included, p.pos.len());
    assert!(h.mean_h_r > 0.05 && h.mean_h_t > 0.05);
    let q = p.translated([0.43 * p.len[0], 0.77 * p.len[1]]);
    let perm = permutation(q.pos.len(), 9);
    let relabelled: Vec<[f64; 2]> = perm.iter().map(|&k| q.pos[k]).collect();
    let g = heterogeneity_periodic(&relabelled, &q.radii, &Boundary::None, &params, &p.periodic)
        .unwrap();
    for (slot, &k) in perm.iter().enumerate() {
        assert!((g.h_r[slot] - h.h_r[k]).abs() < 1e-12, "particle {k}");
        assert!((g.h_t[slot] - h.h_t[k]).abs() < 1e-12, "particle {k}");
    }
    assert!((g.mean_h_r - h.mean_h_r).abs() < 1e-12);
    // Particles whose shell does not reach a side: the same bits as without a box.
    let open = heterogeneity(&p.pos, &p.radii, &Boundary::None, &params).unwrap();
    let mut interior = 0;
    for (i, x) in p.pos.iter().enumerate() {
        let room = x[0].min(p.len[0] - x[0]).min(x[1]).min(p.len[1] - x[1]);
        if room > 0.02 {
            interior += 1;
            assert_eq!(h.h_r[i].to_bits(), open.h_r[i].to_bits(), "particle {i}");
            assert_eq!(h.h_t[i].to_bits(), open.h_t[i].to_bits(), "particle {i}");
        }
    }
    assert!(interior > 100);
    // At the sides the open shells are cut: different degrees.
    let (i, _) = p
        .pos
        .iter()
        .enumerate()
        .find(|(_, x)| x[0] < 0.003)
        .unwrap();
    assert!((h.h_t[i] - open.h_t[i]).abs() > 0.1);
    // A perfect periodic lattice: zero at every particle, sides included.
    let hex = hex_lattice(16, 16, 0.01, 0.0, [0.0, 0.0]);
    let z = heterogeneity_periodic(&hex, &p.radii, &Boundary::None, &params, &p.periodic).unwrap();
    assert_eq!(z.n_included, hex.len());
    assert!(z.h_r.iter().chain(&z.h_t).all(|v| v.abs() < 1e-12));
}

#[test]
fn affine_strain_of_a_periodic_packing_is_recovered_at_every_particle() {
    let p = Packing::new(13);
    let f = [[1.01, 0.0], [0.0, 0.98]];
    let cur_box = PeriodicBox::new(
        Some([0.0, f[0][0] * p.len[0]]),
        Some([0.0, f[1][1] * p.len[1]]),
    )
    .unwrap();
    // The deformed packing, translated by a fraction of its box and wrapped.
    let shift = [0.29 * p.len[0], 0.55 * p.len[1]];
    let cur: Vec<[f64; 2]> = p
        .pos
        .iter()
        .map(|x| cur_box.wrap([f[0][0] * x[0] + shift[0], f[1][1] * x[1] + shift[1]]))
        .collect();
    let nb = k_nearest_periodic(&p.pos, 6, &p.periodic).unwrap();
    let s = particle_strain_periodic(
        &p.pos,
        &cur,
        &nb,
        &StrainParams::default(),
        &p.periodic,
        &cur_box,
    )
    .unwrap();
    for i in 0..p.pos.len() {
        assert!(!s.degenerate[i]);
        assert!(
            max_diff(s.deformation_gradient[i], f) < 1e-12,
            "particle {i}"
        );
        assert!(s.d2min[i] < 1e-26, "particle {i}: {}", s.d2min[i]);
        assert!((s.volumetric[i] - (-0.01)).abs() < 1e-12);
    }
    // Without the boxes the neighbourhoods cut by the wrap give nonsense.
    let wrong = particle_strain(&p.pos, &cur, &nb, &StrainParams::default()).unwrap();
    let bad = (0..p.pos.len())
        .filter(|&i| max_diff(wrong.deformation_gradient[i], f) > 0.5)
        .count();
    assert!(bad > 30, "{bad} particles off");
    // Incremental: two increments of the same map compose.
    let cur2: Vec<[f64; 2]> = cur.iter().map(|x| [1.01 * x[0], 0.98 * x[1]]).collect();
    let box2 = PeriodicBox::new(
        Some([0.0, 1.01 * cur_box.lengths()[0].unwrap()]),
        Some([0.0, 0.98 * cur_box.lengths()[1].unwrap()]),
    )
    .unwrap();
    let inc = incremental_strain_periodic(
        &[&p.pos, &cur, &cur2],
        &[p.periodic, cur_box, box2],
        6,
        &StrainParams::default(),
    )
    .unwrap();
    for step in &inc {
        assert!(
            step.deformation_gradient
                .iter()
                .all(|g| max_diff(*g, f) < 1e-12)
        );
    }
}

/// The periodic paths (padded searches, minimum images, circles across the sides) give
/// the same bits on rayon pools of 1 and 2 threads.
#[test]
fn periodic_results_are_bitwise_identical_for_1_and_2_threads() {
    let p = Packing::sized(48, 17);
    let run = || {
        let mut bits: Vec<u64> = Vec::new();
        let h = heterogeneity_periodic(
            &p.pos,
            &p.radii,
            &Boundary::None,
            &HeterogeneityParams::default(),
            &p.periodic,
        )
        .unwrap();
        bits.extend(h.h_r.iter().chain(&h.h_t).map(|v| v.to_bits()));
        let nb = k_nearest_periodic(&p.pos, 6, &p.periodic).unwrap();
        bits.extend(nb.indices().iter().map(|&i| i as u64));
        let s = particle_strain_periodic(
            &p.pos,
            &p.pos,
            &nb,
            &StrainParams::default(),
            &p.periodic,
            &p.periodic,
        )
        .unwrap();
        bits.extend(s.d2min.iter().map(|v| v.to_bits()));
        let c = p.contacts();
        for t in particle_stress(&p.pos, &p.radii, &c, 1.0).unwrap() {
            bits.extend(t.iter().flatten().map(|v| v.to_bits()));
        }
        let study = couple_stress_size_study(
            &p.pos,
            &p.radii,
            &c,
            &Boundary::None,
            &SizeStudyParams {
                n_centres: 20,
                n_radii: 10,
                ..Default::default()
            },
        )
        .unwrap();
        bits.extend(study.j_of_mean.iter().map(|v| v.to_bits()));
        let fc = force_chains(&p.pos, &p.radii, &c, &ForceChainParams::default()).unwrap();
        bits.extend(
            fc.chains
                .iter()
                .flat_map(|ch| ch.particles.iter().map(|&q| q as u64)),
        );
        bits
    };
    let results: Vec<Vec<u64>> = [1, 2]
        .iter()
        .map(|&n| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .unwrap()
                .install(run)
        })
        .collect();
    assert!(results[0].len() > 20_000);
    assert_eq!(results[0], results[1]);
}
