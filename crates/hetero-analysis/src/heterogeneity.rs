//! Heterogeneous degrees `h_r`, `h_t` of each particle's neighbour shell (SPEC §1), boundary flags, specimen means, histograms.

use std::f64::consts::TAU;

use rayon::prelude::*;

use crate::error::{AnalysisError, Result};
use crate::geometry::Boundary;
use crate::neighbors::{Neighborhoods, knn_map, knn_periodic};
use crate::periodic::PeriodicBox;
use crate::validate;

/// Parameters of the k-nearest heterogeneity analysis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeterogeneityParams {
    /// Neighbours per shell, `n` (dimensionless, >= 3). Default 6: the paper's choice, the
    /// first shell of a hexagonal packing, for which `h_r = h_t = 0`.
    pub n_neighbors: usize,
    /// Width of the excluded band along walls, in mean particle diameters (>= 0).
    /// Default 2 (SPEC §1 [choice]): a shell of 6 nearest reaches about one diameter, so
    /// particles within two diameters of a wall have shells cut or distorted by it.
    pub margin_diameters: f64,
}

impl Default for HeterogeneityParams {
    fn default() -> Self {
        Self {
            n_neighbors: 6,
            margin_diameters: 2.0,
        }
    }
}

impl HeterogeneityParams {
    /// Checks every field ([`heterogeneity`] calls it first): `n_neighbors >= 3`,
    /// `margin_diameters` finite and `>= 0`; the error names the field at fault.
    pub fn validate(&self) -> Result<()> {
        check_shell(self.n_neighbors)?;
        check_margin(self.margin_diameters)
    }
}

/// A shell of `n_neighbors >= 3` (two neighbours give one angle gap, no spread).
pub(crate) fn check_shell(n_neighbors: usize) -> Result<()> {
    if n_neighbors < 3 {
        return Err(AnalysisError::InvalidParameter {
            argument: "n_neighbors",
            reason: format!("{n_neighbors} given; a shell needs at least 3"),
        });
    }
    Ok(())
}

/// A wall margin [mean diameters] finite and `>= 0`.
pub(crate) fn check_margin(margin_diameters: f64) -> Result<()> {
    if !(margin_diameters >= 0.0 && margin_diameters.is_finite()) {
        return Err(AnalysisError::InvalidParameter {
            argument: "margin_diameters",
            reason: format!("{margin_diameters} must be finite and >= 0"),
        });
    }
    Ok(())
}

/// Per-particle heterogeneous degrees and the specimen degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct Heterogeneity {
    /// `h_r = H(r)` per particle (dimensionless); NaN where the shell has < 3 neighbours.
    pub h_r: Vec<f64>,
    /// `h_t = H(theta)` per particle (dimensionless); NaN where the shell has < 3 neighbours.
    pub h_t: Vec<f64>,
    /// Centre closer to a wall than the margin: left out of the specimen means.
    pub near_boundary: Vec<bool>,
    /// Fewer than 3 neighbours (possible for contact neighbour sets): left out too.
    pub incomplete: Vec<bool>,
    /// The margin used [m] (`margin_diameters` x mean diameter).
    pub margin: f64,
    /// Specimen degree `mean(h_r)` over the included particles.
    pub mean_h_r: f64,
    /// Specimen degree `mean(h_t)` over the included particles.
    pub mean_h_t: f64,
    /// Number of particles included in the means.
    pub n_included: usize,
}

impl Heterogeneity {
    /// True when particle `i` counts in the specimen means.
    pub fn included(&self, i: usize) -> bool {
        !self.near_boundary[i] && !self.incomplete[i]
    }

    /// The inclusion mask (see [`Heterogeneity::included`]).
    pub fn included_mask(&self) -> Vec<bool> {
        (0..self.h_r.len()).map(|i| self.included(i)).collect()
    }
}

/// `H(x) = sum_i |x_i - mean(x)| / mean(x)` (SPEC §1): a sum over the n terms, not a mean.
/// Returns NaN for an empty slice or a zero mean.
pub fn degree(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    let mean = values.iter().sum::<f64>() / values.len() as f64;
    if mean == 0.0 {
        return f64::NAN;
    }
    values.iter().map(|x| (x - mean).abs()).sum::<f64>() / mean.abs()
}

/// `(h_r, h_t)` of the shell of `centre` formed by `neighbors`.
///
/// `theta_i` are the angles between consecutive neighbours sorted by polar angle around the
/// centre, the last wrapping to the first, so they sum to `2*pi` whatever the order the
/// neighbours come in.
pub fn shell_degrees(centre: [f64; 2], neighbors: &[[f64; 2]]) -> (f64, f64) {
    let (mut r, mut a) = (Vec::new(), Vec::new());
    shell_from_offsets(
        neighbors
            .iter()
            .map(|q| [q[0] - centre[0], q[1] - centre[1]]),
        &mut r,
        &mut a,
    )
}

/// Sorts the polar angles in place and returns the gaps between consecutive ones, the last
/// wrapping round.
fn gaps(angles: &mut [f64]) -> Vec<f64> {
    angles.sort_unstable_by(f64::total_cmp);
    let n = angles.len();
    let mut t = Vec::with_capacity(n);
    for i in 1..n {
        t.push(angles[i] - angles[i - 1]);
    }
    if n > 0 {
        t.push(TAU - (angles[n - 1] - angles[0]));
    }
    t
}

/// `(h_r, h_t)` from the offsets `q - centre` of a shell's neighbours, using the scratch
/// buffers `r` and `a`. Shared by every neighbour-set path so they agree bit for bit.
fn shell_from_offsets(
    offsets: impl Iterator<Item = [f64; 2]>,
    r: &mut Vec<f64>,
    a: &mut Vec<f64>,
) -> (f64, f64) {
    r.clear();
    a.clear();
    for [dx, dy] in offsets {
        r.push((dx * dx + dy * dy).sqrt());
        a.push(dy.atan2(dx));
    }
    (degree(r), degree(&gaps(a)))
}

thread_local! {
    /// Per-thread scratch for the fused k-nearest path (no allocation per particle).
    static SCRATCH: std::cell::RefCell<(Vec<f64>, Vec<f64>)> =
        const { std::cell::RefCell::new((Vec::new(), Vec::new())) };
}

fn check_common(radii: &[f64], n: usize, boundary: &Boundary) -> Result<()> {
    validate::same_len("radii", radii.len(), "positions", n)?;
    validate::positive_values("radii", radii)?;
    boundary.validate()?;
    if n == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "positions",
            what: "particle",
        });
    }
    Ok(())
}

/// Heterogeneous degrees with the `n_neighbors` nearest neighbours (exact, ties broken by
/// the smaller index; see [`crate::k_nearest`]). The shells are evaluated inside the neighbour
/// search, in cell order, so the 10^6-particle case stays in cache.
///
/// `positions` [m] and `radii` [m] describe the particles; `boundary` gives the walls for
/// the margin flags ([`Boundary::None`] flags nothing).
pub fn heterogeneity(
    positions: &[[f64; 2]],
    radii: &[f64],
    boundary: &Boundary,
    params: &HeterogeneityParams,
) -> Result<Heterogeneity> {
    params.validate()?;
    check_common(radii, positions.len(), boundary)?;
    let (_, shells) = knn_map(positions, params.n_neighbors, "n_neighbors", |best| {
        SCRATCH.with_borrow_mut(|(r, a)| shell_from_offsets(best.iter().map(|c| c.2), r, a))
    })?;
    let per = shells.into_iter().map(|(hr, ht)| (hr, ht, false)).collect();
    assemble(positions, radii, boundary, params.margin_diameters, per)
}

/// [`heterogeneity`] in a periodic box: each shell is the `n_neighbors` nearest images
/// ([`crate::k_nearest_periodic`]), so particles at a periodic side have whole shells,
/// and the offsets to them are minimum images. Without a periodic axis the result is
/// [`heterogeneity`]'s, bit for bit. With one, it equals
/// [`heterogeneity_with_neighbors_periodic`] over `k_nearest_periodic` rows, bit for bit;
/// a particle whose shell does not cross a side gets the same bits as without a box
/// (same offsets, same order). `boundary` still flags particles near walls (a periodic
/// box has none along its periodic axes: pass [`Boundary::None`] or the walls of the
/// open axis).
///
/// Errors as [`heterogeneity`], an invalid `periodic`, and a box too small for the shell
/// (see [`crate::k_nearest_periodic`]).
pub fn heterogeneity_periodic(
    positions: &[[f64; 2]],
    radii: &[f64],
    boundary: &Boundary,
    params: &HeterogeneityParams,
    periodic: &PeriodicBox,
) -> Result<Heterogeneity> {
    periodic.validate()?;
    if !periodic.is_periodic() {
        return heterogeneity(positions, radii, boundary, params);
    }
    params.validate()?;
    check_common(radii, positions.len(), boundary)?;
    let nb = knn_periodic(positions, params.n_neighbors, "n_neighbors", periodic)?;
    let per = shells(positions, &nb, periodic);
    assemble(positions, radii, boundary, params.margin_diameters, per)
}

/// `(h_r, h_t, incomplete)` of every row, offsets as minimum images.
fn shells(
    positions: &[[f64; 2]],
    neighbors: &Neighborhoods,
    periodic: &PeriodicBox,
) -> Vec<(f64, f64, bool)> {
    (0..positions.len())
        .into_par_iter()
        .with_min_len(512)
        .map_init(
            || (Vec::new(), Vec::new()),
            |(r, a): &mut (Vec<f64>, Vec<f64>), i| {
                let ids = neighbors.of(i);
                if ids.len() < 3 {
                    return (f64::NAN, f64::NAN, true);
                }
                let c = positions[i];
                let offsets = ids.iter().map(|&j| periodic.delta(c, positions[j]));
                let (hr, ht) = shell_from_offsets(offsets, r, a);
                (hr, ht, false)
            },
        )
        .collect()
}

/// Heterogeneous degrees over any neighbour sets — k nearest, contacts
/// ([`crate::contact_neighbors`]) or Delaunay ([`crate::delaunay_neighbors`]). Shells with
/// fewer than 3 neighbours get NaN and the `incomplete` flag. With `k_nearest` rows it
/// gives the same values as [`heterogeneity`], bit for bit.
///
/// `margin_diameters`: see [`HeterogeneityParams::margin_diameters`].
///
/// Errors as [`heterogeneity`], plus: coincident positions
/// ([`AnalysisError::DuplicatePoint`], the pair with the smallest first index) — a
/// neighbour on its centre has no polar angle — and a row listing the same neighbour twice
/// ([`AnalysisError::InvalidParameter`] on `neighbors`), which would enter the shell as two
/// coincident neighbours with a zero angle between them.
pub fn heterogeneity_with_neighbors(
    positions: &[[f64; 2]],
    radii: &[f64],
    neighbors: &Neighborhoods,
    boundary: &Boundary,
    margin_diameters: f64,
) -> Result<Heterogeneity> {
    heterogeneity_with_neighbors_periodic(
        positions,
        radii,
        neighbors,
        boundary,
        margin_diameters,
        &PeriodicBox::default(),
    )
}

/// [`heterogeneity_with_neighbors`] in a periodic box: the offset to each listed neighbour
/// is the minimum image, so rows from [`crate::k_nearest_periodic`],
/// [`crate::delaunay_neighbors_periodic`] or contacts across the sides give whole shells.
/// Points coincide when their images do. Without a periodic axis the result is
/// [`heterogeneity_with_neighbors`]'s, bit for bit.
pub fn heterogeneity_with_neighbors_periodic(
    positions: &[[f64; 2]],
    radii: &[f64],
    neighbors: &Neighborhoods,
    boundary: &Boundary,
    margin_diameters: f64,
    periodic: &PeriodicBox,
) -> Result<Heterogeneity> {
    let n = positions.len();
    validate::finite_points("positions", positions)?;
    periodic.validate()?;
    check_common(radii, n, boundary)?;
    check_margin(margin_diameters)?;
    validate::same_len("neighbors", neighbors.len(), "positions", n)?;
    validate::indices_below("neighbors", neighbors.indices(), n)?;
    if periodic.is_periodic() {
        let wrapped: Vec<[f64; 2]> = positions.iter().map(|&x| periodic.wrap(x)).collect();
        validate::distinct_points("positions", &wrapped)?;
    } else {
        validate::distinct_points("positions", positions)?;
    }
    if let Some((i, j)) = (0..n).find_map(|i| {
        let ids = neighbors.of(i);
        ids.iter()
            .enumerate()
            .find(|&(a, j)| ids[..a].contains(j))
            .map(|(_, &j)| (i, j))
    }) {
        return Err(AnalysisError::InvalidParameter {
            argument: "neighbors",
            reason: format!("the row of particle {i} lists neighbour {j} more than once"),
        });
    }
    let per = shells(positions, neighbors, periodic);
    assemble(positions, radii, boundary, margin_diameters, per)
}

/// Boundary flags and specimen means from per-particle `(h_r, h_t, incomplete)`.
/// Errors when no particle is left to average.
fn assemble(
    positions: &[[f64; 2]],
    radii: &[f64],
    boundary: &Boundary,
    margin_diameters: f64,
    per: Vec<(f64, f64, bool)>,
) -> Result<Heterogeneity> {
    let n = positions.len();
    let mean_d = 2.0 * radii.iter().sum::<f64>() / n as f64;
    let margin = margin_diameters * mean_d;
    let mut out = Heterogeneity {
        h_r: Vec::with_capacity(n),
        h_t: Vec::with_capacity(n),
        near_boundary: Vec::with_capacity(n),
        incomplete: Vec::with_capacity(n),
        margin,
        mean_h_r: 0.0,
        mean_h_t: 0.0,
        n_included: 0,
    };
    let (mut sr, mut st) = (0.0, 0.0);
    for (i, (hr, ht, inc)) in per.into_iter().enumerate() {
        let near = boundary.distance(positions[i]) < margin;
        if !near && !inc {
            sr += hr;
            st += ht;
            out.n_included += 1;
        }
        out.h_r.push(hr);
        out.h_t.push(ht);
        out.near_boundary.push(near);
        out.incomplete.push(inc);
    }
    if out.n_included == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "margin_diameters",
            what: "particle with a complete shell away from the walls",
        });
    }
    out.mean_h_r = sr / out.n_included as f64;
    out.mean_h_t = st / out.n_included as f64;
    Ok(out)
}

/// Counts of values in equal-width bins.
#[derive(Debug, Clone, PartialEq)]
pub struct Histogram {
    /// Bin edges, `bins + 1` of them, ascending.
    pub edges: Vec<f64>,
    /// Count per bin; bin `b` holds `edges[b] <= x < edges[b+1]`, the last bin also `x == edges[bins]`.
    pub counts: Vec<usize>,
    /// Values that were finite and selected but outside the range.
    pub outside: usize,
}

/// Histogram of the finite `values` selected by `include` (all when `None`), with `bins`
/// equal bins over `range` (default: the selected values' min..max; a single value gets a
/// unit-wide range centred on it).
pub fn histogram(
    values: &[f64],
    include: Option<&[bool]>,
    bins: usize,
    range: Option<(f64, f64)>,
) -> Result<Histogram> {
    if bins == 0 {
        return Err(AnalysisError::InvalidParameter {
            argument: "bins",
            reason: "must be >= 1".into(),
        });
    }
    if let Some(m) = include {
        validate::same_len("include", m.len(), "values", values.len())?;
    }
    let selected: Vec<f64> = values
        .iter()
        .enumerate()
        .filter(|&(i, v)| v.is_finite() && include.is_none_or(|m| m[i]))
        .map(|(_, &v)| v)
        .collect();
    let (lo, hi) = match range {
        Some((lo, hi)) => {
            if !(lo.is_finite() && hi.is_finite() && hi > lo) {
                return Err(AnalysisError::InvalidParameter {
                    argument: "range",
                    reason: format!("({lo}, {hi}) must be finite with hi > lo"),
                });
            }
            (lo, hi)
        }
        None => {
            if selected.is_empty() {
                return Err(AnalysisError::EmptyRegion {
                    argument: "values",
                    what: "finite value",
                });
            }
            let lo = selected.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = selected.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            if hi > lo {
                (lo, hi)
            } else {
                (lo - 0.5, hi + 0.5)
            }
        }
    };
    let width = (hi - lo) / bins as f64;
    let edges = (0..=bins)
        .map(|b| if b == bins { hi } else { lo + b as f64 * width })
        .collect();
    let mut counts = vec![0usize; bins];
    let mut outside = 0;
    for v in selected {
        if v < lo || v > hi {
            outside += 1;
        } else {
            let b = (((v - lo) / width) as usize).min(bins - 1);
            counts[b] += 1;
        }
    }
    Ok(Histogram {
        edges,
        counts,
        outside,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_validate_names_each_bad_field() {
        assert_eq!(HeterogeneityParams::default().validate(), Ok(()));
        let bad = |p: HeterogeneityParams| match p.validate() {
            Err(AnalysisError::InvalidParameter { argument, .. }) => argument,
            other => panic!("{p:?} gave {other:?}"),
        };
        let d = HeterogeneityParams::default();
        for n_neighbors in [0, 2] {
            let p = HeterogeneityParams { n_neighbors, ..d };
            assert_eq!(bad(p), "n_neighbors");
        }
        for margin_diameters in [-0.5, f64::NAN, f64::INFINITY] {
            let p = HeterogeneityParams {
                margin_diameters,
                ..d
            };
            assert_eq!(bad(p), "margin_diameters");
        }
        let edge = HeterogeneityParams {
            n_neighbors: 3,
            margin_diameters: 0.0,
        };
        assert_eq!(edge.validate(), Ok(()));
    }

    #[test]
    fn degree_is_a_sum_not_a_mean() {
        // x = (1, 2, 3): mean 2, sum |x - 2| = 2, so H = 2/2 = 1.
        assert_eq!(degree(&[1.0, 2.0, 3.0]), 1.0);
        assert_eq!(degree(&[4.0, 4.0, 4.0]), 0.0);
    }

    #[test]
    fn hand_built_shell() {
        // Four neighbours at angles 0, 90, 180, 225 degrees and distances 1, 1, 2, 2.
        // r: mean 1.5, sum |r - 1.5| = 4 * 0.5 = 2, h_r = 2/1.5 = 4/3.
        // theta: gaps 90, 90, 45, 135 degrees; mean 90; sum |.| = 0 + 0 + 45 + 45 = 90,
        // h_t = 90/90 = 1.
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let nb = [[1.0, 0.0], [0.0, 1.0], [-2.0, 0.0], [-2.0 * s, -2.0 * s]];
        let (hr, ht) = shell_degrees([0.0, 0.0], &nb);
        assert!((hr - 4.0 / 3.0).abs() < 1e-15, "h_r {hr}");
        assert!((ht - 1.0).abs() < 1e-15, "h_t {ht}");
        // Any order of the same neighbours gives the same values.
        let (hr2, ht2) = shell_degrees([0.0, 0.0], &[nb[3], nb[1], nb[0], nb[2]]);
        assert!((hr2 - hr).abs() < 1e-15 && (ht2 - ht).abs() < 1e-15);
    }

    #[test]
    fn histogram_counts_and_edges() {
        let h = histogram(
            &[0.0, 0.1, 0.5, 1.0, f64::NAN, 3.0],
            None,
            2,
            Some((0.0, 1.0)),
        )
        .unwrap();
        assert_eq!(h.counts, vec![2, 2]);
        assert_eq!(h.outside, 1);
        assert_eq!(h.edges, vec![0.0, 0.5, 1.0]);
        let m = [true, false, true, true, true, true];
        let h = histogram(&[0.0, 0.1, 0.5, 1.0, f64::NAN, 3.0], Some(&m), 3, None).unwrap();
        assert_eq!(h.counts.iter().sum::<usize>(), 4);
        assert!(matches!(
            histogram(&[1.0], None, 0, None),
            Err(AnalysisError::InvalidParameter {
                argument: "bins",
                ..
            })
        ));
    }
}
