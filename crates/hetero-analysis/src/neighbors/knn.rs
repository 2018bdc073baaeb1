//! Exact k-nearest neighbours on a uniform grid, parallel over particles.

use super::Neighborhoods;
use super::grid::{Candidate, Grid};
use crate::error::{AnalysisError, Result};
use crate::periodic::{Padded, PeriodicBox, initial_cutoff};
use crate::validate;

/// The `k` nearest neighbours of every point by centre distance, exact.
///
/// Each row is sorted by `(squared distance, index)`: among equidistant candidates the
/// smaller index wins, so the result is fully determined by the input and the same for
/// any thread count. A uniform grid (about `k/2` points per cell, at least 2) is searched
/// cell by cell (the 3x3 block first, rings beyond only when needed) until no unvisited
/// cell can hold a point as close as the k-th.
///
/// Errors: `k == 0`, `k >= positions.len()` ([`AnalysisError::TooFewPoints`]), a
/// non-finite coordinate, or two coincident points ([`AnalysisError::DuplicatePoint`],
/// reporting the pair with the smallest first index).
pub fn k_nearest(positions: &[[f64; 2]], k: usize) -> Result<Neighborhoods> {
    Ok(knn_map(positions, k, "k", |_| ())?.0)
}

/// The `k` nearest neighbours of every point in a periodic box: distances are to the
/// nearest image, so particles near one side find their neighbours across it. Rows hold
/// particle ids sorted by `(squared distance to the image, index)`, as [`k_nearest`];
/// without a periodic axis the result is [`k_nearest`]'s, bit for bit.
///
/// How (freud's approach): the positions are wrapped into the box and padded with their
/// images lying within a cutoff of it; the exact grid search runs on the padded set and
/// the images are mapped back to their particles. The result is exact once every
/// particle's k-th distance is within the cutoff (no image left out can then be as
/// close); otherwise the cutoff is doubled and the search repeated.
///
/// Errors as [`k_nearest`] (coincident points are coincident images), an invalid
/// `periodic`, and a box too small for `k`: a k-th neighbour at half a periodic length
/// or more ([`AnalysisError::InvalidParameter`] on `periodic`), where the nearest image
/// is no longer unique and a particle could meet itself or one neighbour twice.
pub fn k_nearest_periodic(
    positions: &[[f64; 2]],
    k: usize,
    periodic: &PeriodicBox,
) -> Result<Neighborhoods> {
    knn_periodic(positions, k, "k", periodic)
}

/// [`k_nearest_periodic`] with `k_argument` naming the parameter that sets `k` in errors.
pub(crate) fn knn_periodic(
    positions: &[[f64; 2]],
    k: usize,
    k_argument: &'static str,
    periodic: &PeriodicBox,
) -> Result<Neighborhoods> {
    periodic.validate()?;
    if !periodic.is_periodic() {
        return Ok(knn_map(positions, k, k_argument, |_| ())?.0);
    }
    validate::finite_points("positions", positions)?;
    let n = positions.len();
    if k == 0 {
        return Err(AnalysisError::InvalidParameter {
            argument: k_argument,
            reason: "at least one neighbour is needed".into(),
        });
    }
    if k >= n {
        return Err(AnalysisError::TooFewPoints {
            argument: k_argument,
            k,
            n,
        });
    }
    let half = 0.5 * periodic.min_length();
    let mut cutoff = initial_cutoff(positions, periodic, k).min(half);
    loop {
        let pad = Padded::new(positions, periodic, cutoff);
        let (rows, kth) = knn_map(&pad.points, k, k_argument, |best| {
            best.last().map_or(f64::INFINITY, |c| c.0)
        })
        .map_err(|e| match e {
            AnalysisError::DuplicatePoint {
                argument,
                first,
                second,
            } => {
                let (a, b) = (pad.source[first], pad.source[second]);
                AnalysisError::DuplicatePoint {
                    argument,
                    first: a.min(b),
                    second: a.max(b),
                }
            }
            other => other,
        })?;
        let (worst, at) = pad
            .home
            .iter()
            .enumerate()
            .map(|(i, &s)| (kth[s], i))
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
        if worst <= cutoff * cutoff {
            if worst >= half * half {
                return Err(too_small(at, worst.sqrt(), half, k_argument));
            }
            let mut indices = Vec::with_capacity(n * k);
            for &s in &pad.home {
                indices.extend(rows.of(s).iter().map(|&q| pad.source[q]));
            }
            let offsets = (0..=n).map(|i| i * k).collect();
            return Ok(Neighborhoods::from_parts_unchecked(offsets, indices));
        }
        if cutoff >= half {
            return Err(too_small(at, worst.sqrt(), half, k_argument));
        }
        cutoff = (2.0 * cutoff).min(half);
    }
}

fn too_small(particle: usize, reach: f64, half: f64, k_argument: &str) -> AnalysisError {
    AnalysisError::InvalidParameter {
        argument: "periodic",
        reason: format!(
            "too small for `{k_argument}` neighbours: those of particle {particle} reach {reach} m, \
             not below half the shortest periodic length ({half} m)"
        ),
    }
}

/// [`k_nearest`] that also maps each particle's sorted candidates (squared distance,
/// index, offset to the neighbour) through `f` while they are in cache. `k_argument` names
/// the parameter that sets `k` in errors.
pub(crate) fn knn_map<T: Send + Clone + Default>(
    positions: &[[f64; 2]],
    k: usize,
    k_argument: &'static str,
    f: impl Fn(&[Candidate]) -> T + Sync,
) -> Result<(Neighborhoods, Vec<T>)> {
    validate::finite_points("positions", positions)?;
    if k == 0 {
        return Err(AnalysisError::InvalidParameter {
            argument: k_argument,
            reason: "at least one neighbour is needed".into(),
        });
    }
    let n = positions.len();
    if k >= n {
        return Err(AnalysisError::TooFewPoints {
            argument: k_argument,
            k,
            n,
        });
    }
    let grid = Grid::new(positions, (k as f64 / 2.0).max(2.0));
    // Queries run in cell order (cache-friendly); rows are then scattered back to the
    // particles' own order. Each row depends only on the input, never on the schedule.
    let order = grid.cell_order();
    let (rows, extra) = grid.knn_in_cell_order(k, f);
    let mut indices = vec![0usize; n * k];
    let mut duplicate = vec![usize::MAX; n];
    let mut values = vec![T::default(); n];
    for (s, (&p, (dup, value))) in order.iter().zip(extra).enumerate() {
        indices[p * k..(p + 1) * k].copy_from_slice(&rows[s * k..(s + 1) * k]);
        duplicate[p] = dup;
        values[p] = value;
    }
    if let Some(first) = duplicate.iter().position(|&d| d != usize::MAX) {
        let second = duplicate[first];
        return Err(AnalysisError::DuplicatePoint {
            argument: "positions",
            first: first.min(second),
            second: first.max(second),
        });
    }
    let offsets = (0..=n).map(|i| i * k).collect();
    Ok((
        Neighborhoods::from_parts_unchecked(offsets, indices),
        values,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// Brute force: all others sorted by (d2, index), first k.
    fn brute(points: &[[f64; 2]], k: usize) -> Vec<Vec<usize>> {
        (0..points.len())
            .map(|p| {
                let mut v: Vec<(f64, usize)> = (0..points.len())
                    .filter(|&j| j != p)
                    .map(|j| {
                        let (dx, dy) = (points[j][0] - points[p][0], points[j][1] - points[p][1]);
                        (dx * dx + dy * dy, j)
                    })
                    .collect();
                v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
                v.iter().take(k).map(|x| x.1).collect()
            })
            .collect()
    }

    #[test]
    fn matches_brute_force_on_random_and_clustered_points() {
        let mut rng = SplitMix64::new(11);
        let mut pts: Vec<[f64; 2]> = (0..1500)
            .map(|_| [rng.uniform(0.0, 3.0), rng.uniform(0.0, 1.0)])
            .collect();
        // A tight cluster and a far outlier stress the cell-size choice and the ring bound.
        pts.extend((0..200).map(|_| [10.0 + 1e-3 * rng.next_f64(), 5.0 + 1e-3 * rng.next_f64()]));
        pts.push([-40.0, 30.0]);
        for k in [1, 3, 6, 12] {
            let nb = k_nearest(&pts, k).unwrap();
            let reference = brute(&pts, k);
            for (p, want) in reference.iter().enumerate() {
                assert_eq!(nb.of(p), want.as_slice(), "k={k} particle {p}");
            }
        }
    }

    #[test]
    fn ties_broken_by_smaller_index_on_integer_lattice() {
        // On an integer square lattice every interior point has 4 neighbours at distance
        // exactly 1 and 4 at sqrt(2): k = 3 and k = 6 cut through exact ties.
        let mut pts = Vec::new();
        for y in 0..9 {
            for x in 0..9 {
                pts.push([x as f64, y as f64]);
            }
        }
        for k in [3, 6] {
            let nb = k_nearest(&pts, k).unwrap();
            let reference = brute(&pts, k);
            for (p, want) in reference.iter().enumerate() {
                assert_eq!(nb.of(p), want.as_slice(), "k={k} particle {p}");
            }
        }
        // Particle 40 = (4,4): its unit-distance neighbours are 31, 39, 41, 49.
        assert_eq!(k_nearest(&pts, 3).unwrap().of(40), &[31, 39, 41]);
    }

    /// Millimetre spacing at 1e6 m from the origin: the coordinates carry ~1e-10 m of
    /// rounding, far more than 1e-9 of a cell; the search must stay exact, ties included
    /// (an unjittered square lattice, where every interior point has four neighbours at
    /// exactly the same distance in floating point along each axis).
    #[test]
    fn exact_far_from_the_origin() {
        let mut rng = SplitMix64::new(5);
        let (x0, y0, a) = (1.0e6, -2.0e6, 1e-3);
        let mut pts: Vec<[f64; 2]> = Vec::new();
        for j in 0..30 {
            for i in 0..30 {
                pts.push([x0 + i as f64 * a, y0 + j as f64 * a]);
            }
        }
        pts.extend((0..900).map(|_| {
            [
                x0 + 0.03 + rng.uniform(0.0, 0.03),
                y0 + rng.uniform(0.0, 0.03),
            ]
        }));
        for k in [3, 4, 6, 8] {
            let nb = k_nearest(&pts, k).unwrap();
            let reference = brute(&pts, k);
            for (p, want) in reference.iter().enumerate() {
                assert_eq!(nb.of(p), want.as_slice(), "k={k} particle {p}");
            }
        }
    }

    #[test]
    fn collinear_points_work() {
        let pts: Vec<[f64; 2]> = (0..50).map(|i| [i as f64 * 0.1, 2.0]).collect();
        let nb = k_nearest(&pts, 2).unwrap();
        assert_eq!(nb.of(0), &[1, 2]);
        assert_eq!(nb.of(10), &[9, 11]);
    }

    #[test]
    fn bad_input() {
        let pts = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        assert!(matches!(
            k_nearest(&pts, 3),
            Err(AnalysisError::TooFewPoints { k: 3, n: 3, .. })
        ));
        assert!(matches!(
            k_nearest(&pts, 0),
            Err(AnalysisError::InvalidParameter { argument: "k", .. })
        ));
        assert!(matches!(
            k_nearest(&[[0.0, 0.0], [f64::NAN, 1.0], [2.0, 2.0]], 1),
            Err(AnalysisError::NonFinite {
                argument: "positions",
                index: 1
            })
        ));
        assert!(matches!(
            k_nearest(&[[0.0, 0.0], [1.0, 1.0], [3.0, 0.0], [1.0, 1.0]], 1),
            Err(AnalysisError::DuplicatePoint {
                argument: "positions",
                first: 1,
                second: 3
            })
        ));
        assert!(matches!(
            k_nearest(&[[0.0, f64::INFINITY], [1.0, 1.0]], 1),
            Err(AnalysisError::NonFinite {
                argument: "positions",
                index: 0
            })
        ));
    }
}
