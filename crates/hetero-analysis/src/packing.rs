//! The covariates of a packing beside its heterogeneous degrees (SPEC §9): hexatic order
//! `psi6` of the 6-neighbour shell, mechanical coordination without rattlers, overlaps
//! over the pair's mean diameter and the 2D porosity of a box — on plain arrays, so they
//! apply to packings from any source.

use rayon::prelude::*;

use crate::contacts::Contacts;
use crate::error::{AnalysisError, Result};
use crate::geometry::Boundary;
use crate::heterogeneity::{check_margin, check_shell};
use crate::neighbors::knn_periodic;
use crate::periodic::PeriodicBox;
use crate::validate;

/// Parameters of [`packing_structure`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PackingParams {
    /// Neighbours of the hexatic shell (>= 3). Default 6: the first shell of a
    /// hexagonal packing, the shell of the heterogeneous degrees.
    pub n_neighbors: usize,
    /// Width of the band along walls left out of the `psi6` means, in mean diameters
    /// (>= 0). Default 2, the heterogeneity's margin (a wall cuts the shells there).
    pub margin_diameters: f64,
}

impl Default for PackingParams {
    fn default() -> Self {
        Self {
            n_neighbors: 6,
            margin_diameters: 2.0,
        }
    }
}

impl PackingParams {
    /// Checks every field ([`packing_structure`] calls it): `n_neighbors >= 3`,
    /// `margin_diameters` finite and `>= 0`; the error names the field at fault.
    pub fn validate(&self) -> Result<()> {
        check_shell(self.n_neighbors)?;
        check_margin(self.margin_diameters)
    }
}

/// The structure of a packing.
#[derive(Debug, Clone, PartialEq)]
pub struct PackingStructure {
    /// Per particle, `psi6_i = (1/n) sum_j exp(6 i theta_ij)` over its `n_neighbors`
    /// nearest neighbours, as `[re, im]`; `theta_ij` the polar angle of the branch
    /// vector (a minimum image in a periodic box).
    pub psi6_particle: Vec<[f64; 2]>,
    /// Centre closer to a wall than the margin: left out of the `psi6` means.
    pub near_boundary: Vec<bool>,
    /// Local hexatic order `mean_i |psi6_i|` over the particles away from walls: 1 for
    /// a perfect hexagonal lattice of any orientation or grain structure, about 0.6
    /// for a random dense packing of equal disks (the `psi6` of SPEC §9).
    pub psi6: f64,
    /// Global hexatic order `|mean_i psi6_i|`: 1 for one hexagonal crystal, near 0 when
    /// the local orientations are uncorrelated across the packing.
    pub psi6_global: f64,
    /// Particles in the `psi6` means.
    pub n_included: usize,
    /// Mechanical coordination without rattlers (Thornton 2000):
    /// `(sum_p c_p - N_1) / (N - N_0 - N_1)`, `c_p` the contacts of particle `p` (wall
    /// contacts included), `N_0`, `N_1` the particles with none and with one; 0 when
    /// every particle is a rattler.
    pub mechanical_coordination: f64,
    /// Particles with fewer than two contacts.
    pub rattlers: usize,
    /// Mean over contacts of overlap / d: `r_i + r_j - |x_j - x_i|` over the pair's
    /// mean diameter `r_i + r_j`; a wall contact `r - distance to its wall` over `2 r`,
    /// its wall the one of the boundary nearest to the contact point. NaN without
    /// contacts.
    pub mean_overlap: f64,
    /// Largest overlap / d over the contacts; NaN without contacts.
    pub max_overlap: f64,
    /// Contacts in the overlap figures (particle pairs, plus wall contacts when a
    /// boundary locates the walls).
    pub n_overlaps: usize,
    /// `1 - sum(pi r^2) / area` of a [`Boundary::Box`] (every disk counted whole, as
    /// disks between walls are); NaN for other boundaries, which have no area.
    pub porosity: f64,
}

/// The structure of the packing `positions` [m], `radii` [m] with its `contacts`
/// (their pairs and wall particles; points and forces are not used): hexatic order,
/// mechanical coordination, overlaps and porosity ([`PackingStructure`]). `boundary`
/// flags the particles near walls out of the `psi6` means, measures the overlaps of
/// wall contacts (with [`Boundary::None`] they count in the coordination only) and
/// gives the box of the porosity. A periodic box in `contacts` makes the shells and
/// branch vectors minimum images.
///
/// Errors: lengths, non-finite or non-positive values, contact indices out of range, a
/// self-contact, `n_neighbors < 3` or not below the particle count, an invalid margin,
/// coincident positions in a shell ([`AnalysisError::DuplicatePoint`]), no particle
/// away from the walls.
pub fn packing_structure(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    boundary: &Boundary,
    params: &PackingParams,
) -> Result<PackingStructure> {
    let n = positions.len();
    if n == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "positions",
            what: "particle",
        });
    }
    validate::finite_points("positions", positions)?;
    validate::same_len("radii", radii.len(), "positions", n)?;
    validate::positive_values("radii", radii)?;
    boundary.validate()?;
    contacts.validate(n)?;
    params.validate()?;
    let periodic: &PeriodicBox = &contacts.periodic;
    let nb = knn_periodic(positions, params.n_neighbors, "n_neighbors", periodic)?;
    // Each shell's psi6, or the neighbour on its centre (no polar angle).
    let shells: Vec<std::result::Result<[f64; 2], usize>> = (0..n)
        .into_par_iter()
        .with_min_len(512)
        .map(|i| {
            let c = positions[i];
            let ids = nb.of(i);
            let (mut re, mut im) = (0.0, 0.0);
            for &j in ids {
                let d = periodic.delta(c, positions[j]);
                if d[0] == 0.0 && d[1] == 0.0 {
                    return Err(j);
                }
                let t = 6.0 * d[1].atan2(d[0]);
                re += t.cos();
                im += t.sin();
            }
            let k = ids.len() as f64;
            Ok([re / k, im / k])
        })
        .collect();
    let mut psi6_particle = Vec::with_capacity(n);
    for (i, shell) in shells.into_iter().enumerate() {
        // The first in index order, whatever the thread count.
        match shell {
            Ok(p) => psi6_particle.push(p),
            Err(j) => {
                return Err(AnalysisError::DuplicatePoint {
                    argument: "positions",
                    first: i.min(j),
                    second: i.max(j),
                });
            }
        }
    }
    let mean_d = 2.0 * radii.iter().sum::<f64>() / n as f64;
    let margin = params.margin_diameters * mean_d;
    let near_boundary: Vec<bool> = positions
        .iter()
        .map(|&x| boundary.distance(x) < margin)
        .collect();
    let (mut local, mut sum, mut n_included) = (0.0, [0.0, 0.0], 0usize);
    for (p, &near) in psi6_particle.iter().zip(&near_boundary) {
        if !near {
            local += p[0].hypot(p[1]);
            sum[0] += p[0];
            sum[1] += p[1];
            n_included += 1;
        }
    }
    if n_included == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "margin_diameters",
            what: "particle away from the walls",
        });
    }
    let k = n_included as f64;

    let mut count = vec![0u64; n];
    let (mut osum, mut omax, mut n_overlaps) = (0.0f64, f64::NEG_INFINITY, 0usize);
    for &[i, j] in contacts.pairs {
        count[i] += 1;
        count[j] += 1;
        let d = contacts.arm(positions[i], positions[j]);
        let o = (radii[i] + radii[j] - d[0].hypot(d[1])) / (radii[i] + radii[j]);
        osum += o;
        omax = omax.max(o);
        n_overlaps += 1;
    }
    for (&i, &point) in contacts.wall_particles.iter().zip(contacts.wall_points) {
        count[i] += 1;
        if let Some(gap) = wall_gap(boundary, point, positions[i]) {
            let o = (radii[i] - gap) / (2.0 * radii[i]);
            osum += o;
            omax = omax.max(o);
            n_overlaps += 1;
        }
    }
    let n0 = count.iter().filter(|&&c| c == 0).count();
    let n1 = count.iter().filter(|&&c| c == 1).count();
    let total: u64 = count.iter().sum();
    let active = n - n0 - n1;
    let porosity = match boundary {
        Boundary::Box { min, max } => {
            let solid: f64 = radii.iter().map(|r| std::f64::consts::PI * r * r).sum();
            1.0 - solid / ((max[0] - min[0]) * (max[1] - min[1]))
        }
        _ => f64::NAN,
    };
    Ok(PackingStructure {
        psi6_particle,
        near_boundary,
        psi6: local / k,
        psi6_global: (sum[0] / k).hypot(sum[1] / k),
        n_included,
        mechanical_coordination: if active == 0 {
            0.0
        } else {
            (total - n1 as u64) as f64 / active as f64
        },
        rattlers: n0 + n1,
        mean_overlap: if n_overlaps == 0 {
            f64::NAN
        } else {
            osum / n_overlaps as f64
        },
        max_overlap: if n_overlaps == 0 { f64::NAN } else { omax },
        n_overlaps,
        porosity,
    })
}

/// The distance from `centre` to the wall of a wall contact at `point`: the wall line
/// of `boundary` nearest to the contact point (a disk in a corner touches two walls,
/// each its own contact). None without walls.
fn wall_gap(boundary: &Boundary, point: [f64; 2], centre: [f64; 2]) -> Option<f64> {
    match boundary {
        Boundary::None => None,
        Boundary::Box { min, max } => {
            // (distance of the point to the side, distance of the centre to it)
            let sides = [
                ((point[0] - min[0]).abs(), centre[0] - min[0]),
                ((max[0] - point[0]).abs(), max[0] - centre[0]),
                ((point[1] - min[1]).abs(), centre[1] - min[1]),
                ((max[1] - point[1]).abs(), max[1] - centre[1]),
            ];
            sides
                .into_iter()
                .min_by(|a, b| a.0.total_cmp(&b.0))
                .map(|s| s.1)
        }
        Boundary::Walls(walls) => walls
            .iter()
            .map(|w| {
                let n = w.normal[0].hypot(w.normal[1]);
                let along = |x: [f64; 2]| {
                    ((x[0] - w.point[0]) * w.normal[0] + (x[1] - w.point[1]) * w.normal[1]).abs()
                        / n
                };
                (along(point), along(centre))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|s| s.1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_validate_names_each_bad_field() {
        let d = PackingParams::default();
        assert_eq!(d.validate(), Ok(()));
        let bad = |p: PackingParams| match p.validate() {
            Err(AnalysisError::InvalidParameter { argument, .. }) => argument,
            other => panic!("{p:?} gave {other:?}"),
        };
        for n_neighbors in [0, 2] {
            assert_eq!(bad(PackingParams { n_neighbors, ..d }), "n_neighbors");
        }
        for margin_diameters in [-1.0, f64::NAN, f64::INFINITY] {
            let p = PackingParams {
                margin_diameters,
                ..d
            };
            assert_eq!(bad(p), "margin_diameters");
        }
    }

    fn lattice(nx: usize, ny: usize, d: f64, angle: f64) -> Vec<[f64; 2]> {
        let (c, s) = (angle.cos(), angle.sin());
        let mut p = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let x = i as f64 * d + if j % 2 == 1 { 0.5 * d } else { 0.0 };
                let y = j as f64 * d * 3f64.sqrt() / 2.0;
                p.push([c * x - s * y, s * x + c * y]);
            }
        }
        p
    }

    #[test]
    fn a_hexagonal_lattice_is_fully_ordered_in_any_orientation() {
        let d = 0.01;
        for angle in [0.0f64, 0.3, 1.1] {
            // A lattice rotated by `angle` and cut to a square, whose sides are the box
            // that keeps the cut shells at its edges out of the means.
            let (c, s) = (angle.cos(), angle.sin());
            let p: Vec<[f64; 2]> = lattice(40, 40, d, 0.0)
                .into_iter()
                .map(|p| [p[0] - 0.2, p[1] - 0.17])
                .map(|p| [c * p[0] - s * p[1], s * p[0] + c * p[1]])
                .filter(|p| p[0].abs() < 0.1 && p[1].abs() < 0.1)
                .collect();
            let r = vec![0.5 * d; p.len()];
            let b = Boundary::Box {
                min: [-0.1, -0.1],
                max: [0.1, 0.1],
            };
            let s = packing_structure(&p, &r, &Contacts::default(), &b, &PackingParams::default())
                .unwrap();
            // Exact up to the rounding of 6 cosines of multiples of 2 pi.
            assert!((s.psi6 - 1.0).abs() < 1e-12, "psi6 {} at {angle}", s.psi6);
            assert!((s.psi6_global - 1.0).abs() < 1e-12);
            assert!(s.n_included > 50);
            assert!(s.mean_overlap.is_nan() && s.n_overlaps == 0);
            assert_eq!(s.mechanical_coordination, 0.0);
            assert_eq!(s.rattlers, p.len());
        }
    }

    #[test]
    fn two_grains_keep_their_local_order_but_not_the_global_one() {
        let d = 0.01;
        // Two square grains of lattice, the second rotated by 15 degrees (90 degrees in
        // the hexatic phase `6 theta`), 0.1 m apart; walls along their edges keep the
        // cut shells out of the means.
        let grain = |angle: f64, centre: [f64; 2], x: [f64; 2]| -> Vec<[f64; 2]> {
            let (c, s) = (angle.cos(), angle.sin());
            lattice(80, 80, d, 0.0)
                .into_iter()
                .map(|p| [p[0] - 0.4, p[1] - 0.35])
                .map(|p| {
                    [
                        c * p[0] - s * p[1] + centre[0],
                        s * p[0] + c * p[1] + centre[1],
                    ]
                })
                .filter(|p| p[0] > x[0] && p[0] < x[1] && p[1] > 0.05 && p[1] < 0.25)
                .collect()
        };
        let mut p = grain(0.0, [0.15, 0.15], [0.05, 0.25]);
        let a = p.len();
        p.extend(grain(15f64.to_radians(), [0.45, 0.15], [0.35, 0.55]));
        let b = p.len() - a;
        let wall = |point: [f64; 2], normal: [f64; 2]| crate::geometry::Wall { point, normal };
        let walls = Boundary::Walls(vec![
            wall([0.05, 0.0], [1.0, 0.0]),
            wall([0.25, 0.0], [1.0, 0.0]),
            wall([0.35, 0.0], [1.0, 0.0]),
            wall([0.55, 0.0], [1.0, 0.0]),
            wall([0.0, 0.05], [0.0, 1.0]),
            wall([0.0, 0.25], [0.0, 1.0]),
        ]);
        let r = vec![0.5 * d; p.len()];
        let s = packing_structure(
            &p,
            &r,
            &Contacts::default(),
            &walls,
            &PackingParams::default(),
        )
        .unwrap();
        assert!((s.psi6 - 1.0).abs() < 1e-9, "local {}", s.psi6);
        // The included particles of each grain: their psi6 are 1 and i.
        let na = s.near_boundary[..a].iter().filter(|&&x| !x).count() as f64;
        let nb = s.near_boundary[a..].iter().filter(|&&x| !x).count() as f64;
        assert!(na > 100.0 && nb > 100.0 && b > 0);
        let expected = na.hypot(nb) / (na + nb);
        assert!(
            (s.psi6_global - expected).abs() < 1e-9,
            "global {} against {expected}",
            s.psi6_global
        );
        assert!(s.porosity.is_nan());
    }

    #[test]
    fn coordination_overlaps_and_porosity_of_a_known_cluster() {
        // A chain of three disks of radius 1 (centres 1.9 apart: overlap 0.1, /d 0.05),
        // the last against the wall y = 0 (distance 0.8: overlap 0.2, /d 0.1), and one
        // rattler far away with one contact it does not have.
        let p = [[0.0, 5.0], [1.9, 5.0], [3.8, 5.0], [3.8, 0.8], [10.0, 10.0]];
        let r = [1.0; 5];
        let pairs = [[0, 1], [1, 2], [2, 3]];
        let pts = [[0.0; 2]; 3];
        let f = [[0.0; 2]; 3];
        let wp = [3usize];
        let wpt = [[3.8, 0.0]];
        let wf = [[0.0, 1.0]];
        let c = Contacts::new(&pairs, &pts, &f).with_walls(&wp, &wpt, &wf);
        let b = Boundary::Box {
            min: [-20.0, 0.0],
            max: [20.0, 20.0],
        };
        let params = PackingParams {
            n_neighbors: 3,
            margin_diameters: 0.0,
        };
        let s = packing_structure(&p, &r, &c, &b, &params).unwrap();
        // Contacts per particle: 1, 2, 2, 2 (one wall), 0: N0 = 1, N1 = 1,
        // (7 - 1) / (5 - 2) = 2.
        assert_eq!(s.rattlers, 2);
        assert!((s.mechanical_coordination - 2.0).abs() < 1e-15);
        // Pair 2-3: centres 4.2 apart, overlap -2.2 (a listed contact that does not touch
        // is measured as it is, negative).
        let pair = [0.05, 0.05, (2.0 - 4.2) / 2.0];
        let wall = 0.1;
        let mean = (pair.iter().sum::<f64>() + wall) / 4.0;
        assert!((s.mean_overlap - mean).abs() < 1e-14, "{}", s.mean_overlap);
        assert!((s.max_overlap - 0.1).abs() < 1e-14);
        assert_eq!(s.n_overlaps, 4);
        let por = 1.0 - 5.0 * std::f64::consts::PI / 800.0;
        assert!((s.porosity - por).abs() < 1e-15);
        // A disk in the corner touches both walls: each contact is measured against its
        // own wall (0.9 from x = 0: overlap 0.1, /d 0.05; 0.8 from y = 0: /d 0.1).
        let corner = [[0.9, 0.8], [5.0, 5.0], [7.0, 5.0], [5.0, 7.0]];
        let wp = [0usize, 0];
        let wpt = [[0.0, 0.8], [0.9, 0.0]];
        let wf = [[1.0, 0.0], [0.0, 1.0]];
        let none: [[usize; 2]; 0] = [];
        let c2 = Contacts::new(&none, &[], &[]).with_walls(&wp, &wpt, &wf);
        let b2 = Boundary::Box {
            min: [0.0, 0.0],
            max: [20.0, 20.0],
        };
        let s2 = packing_structure(&corner, &r[..4], &c2, &b2, &params).unwrap();
        assert!(
            (s2.mean_overlap - 0.075).abs() < 1e-15,
            "{}",
            s2.mean_overlap
        );
        assert!((s2.max_overlap - 0.1).abs() < 1e-15);
        // Without a boundary: wall contacts count for coordination, not for overlaps.
        let s = packing_structure(&p, &r, &c, &Boundary::None, &params).unwrap();
        assert_eq!(s.n_overlaps, 3);
        assert!((s.mechanical_coordination - 2.0).abs() < 1e-15);
        assert!(s.porosity.is_nan());
    }

    #[test]
    fn bad_input_names_the_argument() {
        let p = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]];
        let c = Contacts::default();
        let e = packing_structure(
            &p,
            &[1.0; 3],
            &c,
            &Boundary::None,
            &PackingParams::default(),
        );
        assert!(matches!(
            e,
            Err(AnalysisError::LengthMismatch {
                argument: "radii",
                ..
            })
        ));
        let params = PackingParams {
            n_neighbors: 2,
            ..Default::default()
        };
        let e = packing_structure(&p, &[0.1; 4], &c, &Boundary::None, &params);
        assert!(matches!(
            e,
            Err(AnalysisError::InvalidParameter {
                argument: "n_neighbors",
                ..
            })
        ));
        let params = PackingParams {
            n_neighbors: 3,
            ..Default::default()
        };
        let q = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 0.0]];
        let e = packing_structure(&q, &[0.1; 4], &c, &Boundary::None, &params);
        assert!(matches!(
            e,
            Err(AnalysisError::DuplicatePoint {
                first: 1,
                second: 3,
                ..
            })
        ));
    }
}
