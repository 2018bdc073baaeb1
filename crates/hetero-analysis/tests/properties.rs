//! Properties of the heterogeneous degrees and of particle strain that hold for all
//! inputs, checked with proptest on generated packings:
//!
//! - `h_r`, `h_t` are invariant under translation, rotation and scaling of the
//!   packing, under relabelling of its particles, and, in a periodic box, under the
//!   choice of each particle's image and a translation of everything modulo the box;
//! - they are zero on any hexagonal lattice (any spacing, orientation and size, open
//!   or periodic), away from its edges;
//! - particle strain recovers any affine map `x = F X + t` exactly, up to rounding.
//!
//! Packings are jittered square lattices of 4 to 16 x 4 to 16 sites at spacings from
//! 1 um to 1 km, with jitter up to 0.35 of the spacing, placed up to 1000 spacings from
//! the origin. Exact cases (translations by representable steps of dyadic coordinates,
//! scalings by powers of two, relabelling) are compared bit for bit; the others against
//! a bound derived from the round-off of the transform (see [`tolerance`]).
//!
//! Runs are deterministic: a fixed seed (`PROPTEST_RNG_SEED` overrides it,
//! `PROPTEST_CASES` the case counts) and no failure files.

mod common;

use std::cell::Cell;

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

use common::permutation;
use hetero_analysis::{
    Boundary, Heterogeneity, HeterogeneityParams, PeriodicBox, SplitMix64, StrainParams, Wall,
    heterogeneity, heterogeneity_periodic, k_nearest, k_nearest_periodic, particle_strain,
};

/// Seed of every run unless `PROPTEST_RNG_SEED` is set [choice: "granhet" in ASCII].
const SEED: u64 = 0x0067_7261_6e68_6574;

/// A deterministic configuration of `cases` cases, without failure persistence.
fn config(cases: u32) -> Config {
    let env = Config::default();
    Config {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            env.cases
        } else {
            cases
        },
        rng_seed: match env.rng_seed {
            RngSeed::Random => RngSeed::Fixed(SEED),
            fixed => fixed,
        },
        failure_persistence: None,
        ..env
    }
}

/// Runs `test` on `cases` values of `strategy` (or `PROPTEST_CASES`); panics with the
/// shrunk input on failure. Returns the number of cases run.
fn check<S: Strategy>(
    cases: u32,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> usize
where
    S::Value: std::fmt::Debug,
{
    let config = config(cases);
    let n = config.cases as usize;
    let mut runner = TestRunner::new(config);
    if let Err(e) = runner.run(&strategy, test) {
        panic!("{e}");
    }
    n
}

/// Unit round-off of `f64`, `2^-53`.
const U: f64 = f64::EPSILON / 2.0;

/// A jittered square lattice: `nx x ny` sites at `spacing`, each moved by up to
/// `jitter` spacings, offset from the origin by `origin` spacings.
#[derive(Debug, Clone, Copy)]
struct Packing {
    nx: usize,
    ny: usize,
    spacing: f64,
    jitter: f64,
    origin: [f64; 2],
    seed: u64,
}

impl Packing {
    /// Site positions in units of the spacing, before the offset.
    fn unit_sites(&self) -> Vec<[f64; 2]> {
        let mut rng = SplitMix64::new(self.seed);
        let mut out = Vec::with_capacity(self.nx * self.ny);
        for j in 0..self.ny {
            for i in 0..self.nx {
                out.push([
                    i as f64 + 0.5 + rng.uniform(-self.jitter, self.jitter),
                    j as f64 + 0.5 + rng.uniform(-self.jitter, self.jitter),
                ]);
            }
        }
        out
    }

    fn positions(&self) -> Vec<[f64; 2]> {
        let (a, o) = (self.spacing, self.origin);
        self.unit_sites()
            .iter()
            .map(|p| [(o[0] + p[0]) * a, (o[1] + p[1]) * a])
            .collect()
    }

    fn radii(&self) -> Vec<f64> {
        vec![0.45 * self.spacing * (1.0 - self.jitter); self.nx * self.ny]
    }
}

fn packing(jitter: std::ops::Range<f64>) -> impl Strategy<Value = Packing> {
    (
        4usize..=16,
        4usize..=16,
        (-6.0..3.0f64).prop_map(|e| 10f64.powf(e)),
        jitter,
        [-1000.0..1000.0f64, -1000.0..1000.0f64],
        any::<u64>(),
    )
        .prop_map(|(nx, ny, spacing, jitter, origin, seed)| Packing {
            nx,
            ny,
            spacing,
            jitter,
            origin,
            seed,
        })
}

/// Largest coordinate magnitude of a point set.
fn extent(p: &[[f64; 2]]) -> f64 {
    p.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()))
}

/// The bound on the change of `h_r` or `h_t` when every coordinate of a packing of
/// extent `l` carries a round-off of a few units in the last place of `l`, for shells
/// of `k` neighbours at least `d_min` away.
///
/// An offset `x_j - x_i` from coordinates rounded once or twice each (a rotation or a
/// translation rounds each twice) is off by at most `6 u l` per component, so each
/// neighbour distance moves by a relative `eta = 10 u l / d_min` and each polar angle by
/// `eta` radians. `H(r) = sum |r_i - mean| / mean` then moves by at most `4 k eta` (each
/// term by twice the change of `r_i` and of the mean, over a mean of at least
/// `d_min`), and `H(theta)`, whose gaps each move by `2 eta` and whose mean gap is
/// `2 pi / k`, by at most `k^2 eta`. Twice the larger, `2 k^2 eta`, covers both for
/// `k >= 4` and the round-off of the sums themselves (`k u` relative).
fn tolerance(l: f64, d_min: f64, k: usize) -> f64 {
    let eta = 10.0 * U * l / d_min;
    2.0 * (k * k.max(4)) as f64 * eta
}

/// `h_r`, `h_t` equal within `tol` (bits when `tol` is 0) for every particle whose
/// `k`-th and `(k+1)`-th neighbours are separable: a near-tie between them (within
/// `1000 tol` of the distance) may pick either under round-off, a discontinuity of
/// the k-nearest shell that no invariance can remove.
/// Returns the largest difference found as a fraction of `tol`.
fn same_degrees(
    a: &Heterogeneity,
    b: &Heterogeneity,
    robust: &[bool],
    tol: f64,
) -> Result<f64, TestCaseError> {
    prop_assert_eq!(a.h_r.len(), b.h_r.len());
    let mut worst = 0.0f64;
    for (i, _) in robust.iter().enumerate().filter(|(_, keep)| **keep) {
        for (name, x, y) in [("h_r", a.h_r[i], b.h_r[i]), ("h_t", a.h_t[i], b.h_t[i])] {
            if tol == 0.0 {
                prop_assert_eq!(
                    x.to_bits(),
                    y.to_bits(),
                    "{} of particle {}: {} against {}",
                    name,
                    i,
                    x,
                    y
                );
            } else {
                prop_assert!(
                    (x - y).abs() <= tol,
                    "{} of particle {}: {} against {} (tolerance {:e})",
                    name,
                    i,
                    x,
                    y,
                    tol
                );
                worst = worst.max((x - y).abs() / tol);
            }
        }
    }
    Ok(worst)
}

/// For each particle the relative gap `(d_(k+1) - d_k) / d_(k+1)` between its `k`-th
/// and `(k+1)`-th neighbour distances, and the smallest neighbour distance of any
/// shell; `None` when the box is too small for `k + 1` neighbours.
fn shell_gaps(positions: &[[f64; 2]], k: usize, periodic: &PeriodicBox) -> Option<(Vec<f64>, f64)> {
    let nb = k_nearest_periodic(positions, k + 1, periodic).ok()?;
    let mut d_min = f64::INFINITY;
    let gaps = (0..positions.len())
        .map(|i| {
            let d: Vec<f64> = nb
                .of(i)
                .iter()
                .map(|&j| {
                    let v = periodic.delta(positions[i], positions[j]);
                    v[0].hypot(v[1])
                })
                .collect();
            d_min = d_min.min(d[0]);
            (d[k] - d[k - 1]) / d[k]
        })
        .collect();
    Some((gaps, d_min))
}

/// The particles whose shells no round-off of size `tol` can change.
fn robust(gaps: &[f64], tol: f64) -> Vec<bool> {
    gaps.iter().map(|&g| g > 1000.0 * tol).collect()
}

/// A rigid motion and scaling `x -> s R(theta) x + t`.
#[derive(Debug, Clone, Copy)]
struct Motion {
    theta: f64,
    scale: f64,
    shift: [f64; 2],
}

fn apply(m: &Motion, p: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let (c, s) = (m.theta.cos() * m.scale, m.theta.sin() * m.scale);
    p.iter()
        .map(|x| {
            [
                c * x[0] - s * x[1] + m.shift[0],
                s * x[0] + c * x[1] + m.shift[1],
            ]
        })
        .collect()
}

/// 1,000 cases, about 0.4 s. Translation by up to 1000 spacings, rotation by any angle,
/// scaling by 1e-3 to 1e3, and all three at once: the same degrees within
/// [`tolerance`] of the extents before and after.
#[test]
fn heterogeneity_is_invariant_under_rigid_motion_and_scaling() {
    let strategy = (
        packing(0.05..0.35),
        3usize..=8,
        0.0..std::f64::consts::TAU,
        (-3.0..3.0f64).prop_map(|e| 10f64.powf(e)),
        [-1000.0..1000.0f64, -1000.0..1000.0f64],
    );
    let (worst, compared, total) = (Cell::new(0.0f64), Cell::new(0usize), Cell::new(0usize));
    check(1000, strategy, |(p, k, theta, scale, shift)| {
        let pos = p.positions();
        let radii = p.radii();
        let params = HeterogeneityParams {
            n_neighbors: k,
            ..Default::default()
        };
        let h0 = heterogeneity(&pos, &radii, &Boundary::None, &params)
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let a = p.spacing;
        let motions = [
            Motion {
                theta: 0.0,
                scale: 1.0,
                shift: [shift[0] * a, shift[1] * a],
            },
            Motion {
                theta,
                scale: 1.0,
                shift: [0.0, 0.0],
            },
            Motion {
                theta: 0.0,
                scale,
                shift: [0.0, 0.0],
            },
            Motion {
                theta,
                scale,
                shift: [shift[0] * a * scale, shift[1] * a * scale],
            },
        ];
        let (gaps, d_min) = shell_gaps(&pos, k, &PeriodicBox::default())
            .ok_or_else(|| TestCaseError::fail("k + 1 neighbours"))?;
        for m in motions {
            let moved = apply(&m, &pos);
            let r: Vec<f64> = radii.iter().map(|r| r * m.scale).collect();
            let h = heterogeneity(&moved, &r, &Boundary::None, &params)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            // Lengths in the units of the original packing.
            let l = extent(&pos).max(extent(&moved) / m.scale);
            let tol = tolerance(l, d_min, k);
            let mask = robust(&gaps, tol);
            compared.set(compared.get() + mask.iter().filter(|&&r| r).count());
            total.set(total.get() + mask.len());
            worst.set(worst.get().max(same_degrees(&h0, &h, &mask, tol)?));
        }
        Ok(())
    });
    report(worst.get(), compared.get(), total.get());
}

/// Prints how close the differences came to their bound and asserts that near-ties
/// left nearly every shell in the comparison.
fn report(worst: f64, compared: usize, total: usize) {
    eprintln!(
        "largest difference {worst:.2e} of the tolerance; {compared} of {total} shells compared"
    );
    assert!(compared as f64 > 0.95 * total as f64);
}

/// 1,000 cases, about 0.2 s. Exact cases, bit for bit: coordinates on a grid of `2^-20`
/// spacings translated by whole grid steps (every sum is then exact), scaling by a
/// power of two, and any relabelling of the particles (rows are sorted by distance,
/// then index, and the packings have no exact ties).
#[test]
fn heterogeneity_is_exactly_invariant_under_exact_moves_and_relabelling() {
    let strategy = (
        packing(0.05..0.35),
        3usize..=8,
        [-(1i64 << 40)..(1i64 << 40), -(1i64 << 40)..(1i64 << 40)],
        -60i32..60,
        any::<u64>(),
    );
    check(1000, strategy, |(p, k, steps, power, seed)| {
        // Dyadic coordinates: multiples of q = a 2^-20 for a power-of-two spacing a,
        // below 2^31 q in magnitude.
        let a = 2f64.powi(p.spacing.log2().round() as i32);
        let q = a / (1u64 << 20) as f64;
        let grid = |v: f64| (v * (1u64 << 20) as f64).round() * q;
        let pos: Vec<[f64; 2]> = p
            .unit_sites()
            .iter()
            .map(|u| [grid(p.origin[0] + u[0]), grid(p.origin[1] + u[1])])
            .collect();
        let radii = vec![0.3 * a; pos.len()];
        let params = HeterogeneityParams {
            n_neighbors: k,
            ..Default::default()
        };
        let run = |x: &[[f64; 2]], r: &[f64]| {
            heterogeneity(x, r, &Boundary::None, &params)
                .map_err(|e| TestCaseError::fail(e.to_string()))
        };
        let h0 = run(&pos, &radii)?;
        let all = vec![true; pos.len()];
        // Translation by whole steps of q: |coordinates| < 2^51 q, so exact.
        let t = [steps[0] as f64 * q, steps[1] as f64 * q];
        let moved: Vec<[f64; 2]> = pos.iter().map(|x| [x[0] + t[0], x[1] + t[1]]).collect();
        same_degrees(&h0, &run(&moved, &radii)?, &all, 0.0)?;
        // Scaling by 2^power: exact away from overflow and underflow.
        let s = 2f64.powi(power);
        let scaled: Vec<[f64; 2]> = pos.iter().map(|x| [x[0] * s, x[1] * s]).collect();
        let r: Vec<f64> = radii.iter().map(|r| r * s).collect();
        same_degrees(&h0, &run(&scaled, &r)?, &all, 0.0)?;
        // Relabelling: particle perm[i] of the new order is particle i of the old.
        let perm = permutation(pos.len(), seed);
        let relabelled: Vec<[f64; 2]> = perm.iter().map(|&i| pos[i]).collect();
        let h = run(&relabelled, &radii)?;
        for (new, &old) in perm.iter().enumerate() {
            prop_assert_eq!(h.h_r[new].to_bits(), h0.h_r[old].to_bits());
            prop_assert_eq!(h.h_t[new].to_bits(), h0.h_t[old].to_bits());
        }
        // The means sum in index order: a relabelling reorders the sum, which rounds
        // differently by at most `u sum |h_r|` over the count.
        let spread = h0.h_r.iter().map(|h| h.abs()).sum::<f64>() * U;
        prop_assert!((h.mean_h_r - h0.mean_h_r).abs() <= spread);
        Ok(())
    });
}

/// A periodic packing: the jittered lattice fills the box `origin + [0, nx a) x [0,
/// ny a)` exactly.
fn periodic_box(p: &Packing) -> PeriodicBox {
    let a = p.spacing;
    let (x0, y0) = (p.origin[0] * a, p.origin[1] * a);
    PeriodicBox::new(
        Some([x0, x0 + p.nx as f64 * a]),
        Some([y0, y0 + p.ny as f64 * a]),
    )
    .expect("a valid box")
}

/// 1,000 cases, about 0.8 s. In a periodic box: each particle given as another of its
/// images (up to 3 box lengths away), everything translated by any vector and wrapped
/// back into the box, and the particles relabelled: the same degrees, within
/// [`tolerance`] of the largest coordinate (bits for the relabelling).
#[test]
fn heterogeneity_is_invariant_under_periodic_relabelling() {
    let strategy = (
        packing(0.05..0.35),
        3usize..=8,
        any::<u64>(),
        [-1e4..1e4f64, -1e4..1e4f64],
    );
    let (worst, compared, total) = (Cell::new(0.0f64), Cell::new(0usize), Cell::new(0usize));
    check(1000, strategy, |(p, k, seed, shift)| {
        let pos = p.positions();
        let radii = p.radii();
        let b = periodic_box(&p);
        let params = HeterogeneityParams {
            n_neighbors: k,
            ..Default::default()
        };
        let run = |x: &[[f64; 2]]| heterogeneity_periodic(x, &radii, &Boundary::None, &params, &b);
        let h0 = match run(&pos) {
            Ok(h) => h,
            // A box too small for the shell: refused, as documented.
            Err(_) => return Ok(()),
        };
        let [lx, ly] = b.lengths().map(|l| l.unwrap_or(f64::NAN));
        let mut rng = SplitMix64::new(seed);
        let mut pick = || (rng.next_u64() % 7) as f64 - 3.0;
        let images: Vec<[f64; 2]> = pos
            .iter()
            .map(|x| [x[0] + pick() * lx, x[1] + pick() * ly])
            .collect();
        let t = [shift[0] * p.spacing, shift[1] * p.spacing];
        let shifted: Vec<[f64; 2]> = pos
            .iter()
            .map(|x| b.wrap([x[0] + t[0], x[1] + t[1]]))
            .collect();
        let l = extent(&pos)
            .max(extent(&images))
            .max(extent(&[t]) + extent(&pos));
        let Some((gaps, d_min)) = shell_gaps(&pos, k, &b) else {
            return Ok(());
        };
        let tol = tolerance(l, d_min, k);
        for moved in [images, shifted] {
            let h = run(&moved).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let mask = robust(&gaps, tol);
            compared.set(compared.get() + mask.iter().filter(|&&r| r).count());
            total.set(total.get() + mask.len());
            worst.set(worst.get().max(same_degrees(&h0, &h, &mask, tol)?));
        }
        let perm = permutation(pos.len(), seed ^ 1);
        let relabelled: Vec<[f64; 2]> = perm.iter().map(|&i| pos[i]).collect();
        let h = run(&relabelled).map_err(|e| TestCaseError::fail(e.to_string()))?;
        for (new, &old) in perm.iter().enumerate() {
            prop_assert_eq!(h.h_r[new].to_bits(), h0.h_r[old].to_bits());
            prop_assert_eq!(h.h_t[new].to_bits(), h0.h_t[old].to_bits());
        }
        Ok(())
    });
    report(worst.get(), compared.get(), total.get());
}

/// A hexagonal lattice of `nx x ny` sites at spacing `a`, rotated by `angle` and
/// offset by `origin`, with the four lines along its edges (the walls it would be
/// built against).
fn hex_lattice(
    nx: usize,
    ny: usize,
    a: f64,
    angle: f64,
    origin: [f64; 2],
) -> (Vec<[f64; 2]>, Boundary) {
    let (c, s) = (angle.cos(), angle.sin());
    let h = a * 3f64.sqrt() / 2.0;
    let map = |x: f64, y: f64| [origin[0] + c * x - s * y, origin[1] + s * x + c * y];
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let x = i as f64 * a + if j % 2 == 1 { 0.5 * a } else { 0.0 };
            out.push(map(x, j as f64 * h));
        }
    }
    let (w, top) = ((nx as f64 - 0.5) * a, (ny - 1) as f64 * h);
    let walls = [
        (map(0.0, 0.0), [c, s]),
        (map(w, 0.0), [c, s]),
        (map(0.0, 0.0), [-s, c]),
        (map(0.0, top), [-s, c]),
    ]
    .map(|(point, normal)| Wall { point, normal })
    .to_vec();
    (out, Boundary::Walls(walls))
}

/// 500 cases, about 0.1 s. Any spacing (1 um to 1 km), orientation, size (7 to 30 sites
/// a side), offset (up to 1000 spacings) and input order: every particle at least two
/// diameters from the lattice's edges has `h_r = h_t = 0` within [`tolerance`] (its
/// six nearest are the first shell, equidistant at 60 degrees; the next shell is
/// sqrt(3) spacings away, far beyond any round-off).
#[test]
fn heterogeneity_is_zero_on_any_hexagonal_lattice() {
    let strategy = (
        7usize..=30,
        7usize..=30,
        (-6.0..3.0f64).prop_map(|e| 10f64.powf(e)),
        0.0..std::f64::consts::TAU,
        [-1000.0..1000.0f64, -1000.0..1000.0f64],
        any::<u64>(),
    );
    let worst = Cell::new(0.0f64);
    check(500, strategy, |(nx, ny, a, angle, origin, seed)| {
        let (sites, walls) = hex_lattice(nx, ny, a, angle, [origin[0] * a, origin[1] * a]);
        let perm = permutation(sites.len(), seed);
        let pos: Vec<[f64; 2]> = perm.iter().map(|&i| sites[i]).collect();
        let radii = vec![0.5 * a; pos.len()];
        let h = heterogeneity(&pos, &radii, &walls, &HeterogeneityParams::default())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert!(h.n_included > 0);
        let tol = tolerance(extent(&pos), a, 6);
        for i in 0..pos.len() {
            if h.included(i) {
                worst.set(worst.get().max(h.h_r[i].abs().max(h.h_t[i].abs()) / tol));
                prop_assert!(
                    h.h_r[i].abs() <= tol && h.h_t[i].abs() <= tol,
                    "particle {}: h_r {}, h_t {} (tolerance {:e})",
                    i,
                    h.h_r[i],
                    h.h_t[i],
                    tol
                );
            }
        }
        Ok(())
    });
    eprintln!("largest degree {:.2e} of the tolerance", worst.get());
}

/// 500 cases, about 0.1 s. A hexagonal lattice filling a periodic box (4 to 20 sites a
/// row, an even number of 4 to 20 rows, rows along x or along y), at any spacing and
/// box origin: every particle, those at the sides included, has `h_r = h_t = 0`
/// within [`tolerance`].
#[test]
fn heterogeneity_is_zero_on_any_periodic_hexagonal_lattice() {
    let strategy = (
        4usize..=20,
        2usize..=10,
        (-6.0..3.0f64).prop_map(|e| 10f64.powf(e)),
        [-1000.0..1000.0f64, -1000.0..1000.0f64],
        any::<bool>(),
        any::<u64>(),
    );
    let worst = Cell::new(0.0f64);
    check(
        500,
        strategy,
        |(nx, half_ny, a, origin, transpose, seed)| {
            let ny = 2 * half_ny;
            let o = [origin[0] * a, origin[1] * a];
            let (sites, _) = hex_lattice(nx, ny, a, 0.0, o);
            let (lx, ly) = (nx as f64 * a, ny as f64 * a * 3f64.sqrt() / 2.0);
            let (sites, b) = if transpose {
                (
                    sites.iter().map(|p| [p[1], p[0]]).collect(),
                    PeriodicBox::new(Some([o[1], o[1] + ly]), Some([o[0], o[0] + lx])),
                )
            } else {
                (
                    sites,
                    PeriodicBox::new(Some([o[0], o[0] + lx]), Some([o[1], o[1] + ly])),
                )
            };
            let b = b.map_err(|e| TestCaseError::fail(e.to_string()))?;
            let perm = permutation(sites.len(), seed);
            let pos: Vec<[f64; 2]> = perm.iter().map(|&i| sites[i]).collect();
            let radii = vec![0.5 * a; pos.len()];
            let h = heterogeneity_periodic(
                &pos,
                &radii,
                &Boundary::None,
                &HeterogeneityParams::default(),
                &b,
            )
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(h.n_included, pos.len());
            let tol = tolerance(extent(&pos) + lx.max(ly), a, 6);
            for i in 0..pos.len() {
                worst.set(worst.get().max(h.h_r[i].abs().max(h.h_t[i].abs()) / tol));
                prop_assert!(
                    h.h_r[i].abs() <= tol && h.h_t[i].abs() <= tol,
                    "particle {}: h_r {}, h_t {} (tolerance {:e})",
                    i,
                    h.h_r[i],
                    h.h_t[i],
                    tol
                );
            }
            Ok(())
        },
    );
    eprintln!("largest degree {:.2e} of the tolerance", worst.get());
}

/// 1,000 cases, about 0.1 s. For any affine map `x = F X + t` (F with entries up to 3 and
/// `|det F|` at least 0.05, reflections included; `t` up to 1000 spacings), every
/// particle's fit over its 3 to 8 nearest reference neighbours returns `F`, within the
/// round-off bound of the fit, and a residual `D2min` of round-off size.
///
/// The bound: the current positions carry a round-off of `e = 4 u (|F| l + |t|)` per
/// coordinate (`l` the reference extent), so each current branch vector one of `2 e`;
/// the fit `F = (sum b b0^T) A^-1` turns that into at most `2 e k b_max / lambda_min`
/// (`A = sum b0 b0^T`, smallest eigenvalue `lambda_min`, longest reference branch
/// `b_max`), and its own sums add a relative `4 k u kappa` of `|F|`, `kappa` the
/// condition number of `A`. The test allows four times their sum.
#[test]
fn particle_strain_recovers_any_affine_map() {
    let entry = -3.0..3.0f64;
    let strategy = (
        packing(0.1..0.35),
        3usize..=8,
        [entry.clone(), entry.clone(), entry.clone(), entry],
        [-1000.0..1000.0f64, -1000.0..1000.0f64],
    );
    let worst = Cell::new(0.0f64);
    check(1000, strategy, |(p, k, f, t)| {
        let f = [[f[0], f[1]], [f[2], f[3]]];
        let det = f[0][0] * f[1][1] - f[0][1] * f[1][0];
        prop_assume!(det.abs() >= 0.05);
        let reference = p.positions();
        let a = p.spacing;
        let t = [t[0] * a, t[1] * a];
        let current: Vec<[f64; 2]> = reference
            .iter()
            .map(|x| {
                [
                    f[0][0] * x[0] + f[0][1] * x[1] + t[0],
                    f[1][0] * x[0] + f[1][1] * x[1] + t[1],
                ]
            })
            .collect();
        let nb = k_nearest(&reference, k).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let s = particle_strain(&reference, &current, &nb, &StrainParams::default())
            .map_err(|e| TestCaseError::fail(e.to_string()))?;
        let norm_f = f.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
        let l = extent(&reference);
        let e = 4.0 * U * (2.0 * norm_f * l + t[0].abs().max(t[1].abs()));
        for i in 0..reference.len() {
            let b0: Vec<[f64; 2]> = nb
                .of(i)
                .iter()
                .map(|&j| {
                    [
                        reference[j][0] - reference[i][0],
                        reference[j][1] - reference[i][1],
                    ]
                })
                .collect();
            let (mut a00, mut a01, mut a11, mut b_max) = (0.0, 0.0, 0.0, 0.0f64);
            for b in &b0 {
                a00 += b[0] * b[0];
                a01 += b[0] * b[1];
                a11 += b[1] * b[1];
                b_max = b_max.max(b[0].hypot(b[1]));
            }
            let mid = 0.5 * (a00 + a11);
            let rad = (0.25 * (a00 - a11).powi(2) + a01 * a01).sqrt();
            let (lmin, lmax) = (mid - rad, mid + rad);
            if s.degenerate[i] {
                // Only a shell the tolerance calls collinear may be degenerate.
                prop_assert!(lmin <= 1e-9 * (lmin + lmax), "particle {} degenerate", i);
                continue;
            }
            let kk = k as f64;
            let tol = 4.0 * (2.0 * e * kk * b_max / lmin + 4.0 * kk * U * (lmax / lmin) * norm_f);
            let got = s.deformation_gradient[i];
            for (r, c) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                worst.set(worst.get().max((got[r][c] - f[r][c]).abs() / tol));
                prop_assert!(
                    (got[r][c] - f[r][c]).abs() <= tol,
                    "particle {}: F {:?} against {:?} (tolerance {:e})",
                    i,
                    got,
                    f,
                    tol
                );
            }
            // Residuals of size tol b_max in each of k branches.
            prop_assert!(
                s.d2min[i] <= kk * (tol * b_max + 2.0 * e).powi(2),
                "particle {}: D2min {:e}",
                i,
                s.d2min[i]
            );
        }
        Ok(())
    });
    eprintln!("largest error of F {:.2e} of the tolerance", worst.get());
}
