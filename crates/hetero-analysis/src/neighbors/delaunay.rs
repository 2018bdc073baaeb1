//! Delaunay neighbours: particles joined by an edge of the Delaunay triangulation of centres.

use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use super::Neighborhoods;
use crate::error::{AnalysisError, Result};
use crate::validate;

struct Vertex {
    position: Point2<f64>,
    id: usize,
}

impl HasPosition for Vertex {
    type Scalar = f64;
    fn position(&self) -> Point2<f64> {
        self.position
    }
}

/// Delaunay neighbours of every centre (spade's exact-predicate triangulation), rows sorted
/// ascending. Where four or more centres are co-circular (a perfect lattice) the
/// triangulation picks one diagonal; which one is fixed by the input, not by threads.
/// Collinear centres give the chain of consecutive points.
///
/// Errors: non-finite or coincident positions (coincident points have no edge between
/// them), or coordinates spade cannot represent (|x| beyond about 1e150 or below 1e-150
/// in magnitude other than 0).
pub fn delaunay_neighbors(positions: &[[f64; 2]]) -> Result<Neighborhoods> {
    validate::finite_points("positions", positions)?;
    validate::distinct_points("positions", positions)?;
    let n = positions.len();
    let vertices: Vec<Vertex> = positions
        .iter()
        .enumerate()
        .map(|(id, p)| Vertex {
            position: Point2::new(p[0], p[1]),
            id,
        })
        .collect();
    let tri = DelaunayTriangulation::<Vertex>::bulk_load_stable(vertices).map_err(|e| {
        AnalysisError::InvalidParameter {
            argument: "positions",
            reason: format!("cannot be triangulated: {e:?}"),
        }
    })?;
    let mut lists: Vec<Vec<usize>> = vec![Vec::new(); n];
    for edge in tri.undirected_edges() {
        let [a, b] = edge.vertices();
        let (a, b) = (a.data().id, b.data().id);
        lists[a].push(b);
        lists[b].push(a);
    }
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0);
    let mut indices = Vec::new();
    for mut l in lists {
        l.sort_unstable();
        l.dedup();
        indices.extend_from_slice(&l);
        offsets.push(indices.len());
    }
    Ok(Neighborhoods::from_parts_unchecked(offsets, indices))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn square_with_centre() {
        // Four corners and a centre: the centre joins all four, each corner its two
        // adjacent corners and the centre.
        let pts = [[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]];
        let nb = delaunay_neighbors(&pts).unwrap();
        assert_eq!(nb.of(4), &[0, 1, 2, 3]);
        assert_eq!(nb.of(0), &[1, 3, 4]);
        assert_eq!(nb.of(2), &[1, 3, 4]);
    }

    /// Brute force on random points: `a`-`b` is a Delaunay edge iff some circle through
    /// both holds no other point. With centres `m + t n` (`m` the midpoint, `n` normal to
    /// `a b`), a point `p` at `s = n . (p - m)` lies inside for `t > tau_p` (`s > 0`) or
    /// `t < tau_p` (`s < 0`), `tau_p = (|p - m|^2 - |a - m|^2) / (2 s)`; an empty circle
    /// exists iff `max_{s<0} tau <= min_{s>0} tau`. Random points are in general
    /// position, so no pair sits on the boundary of the criterion.
    #[test]
    fn matches_empty_circle_brute_force() {
        let mut rng = crate::rng::SplitMix64::new(17);
        let pts: Vec<[f64; 2]> = (0..150).map(|_| [rng.next_f64(), rng.next_f64()]).collect();
        let nb = delaunay_neighbors(&pts).unwrap();
        for a in 0..pts.len() {
            let mut want = Vec::new();
            for b in 0..pts.len() {
                if a == b {
                    continue;
                }
                let m = [0.5 * (pts[a][0] + pts[b][0]), 0.5 * (pts[a][1] + pts[b][1])];
                let n = [-(pts[b][1] - pts[a][1]), pts[b][0] - pts[a][0]];
                let ra = (pts[a][0] - m[0]).powi(2) + (pts[a][1] - m[1]).powi(2);
                let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
                for (p, q) in pts.iter().enumerate() {
                    if p == a || p == b {
                        continue;
                    }
                    let d = [q[0] - m[0], q[1] - m[1]];
                    let s = n[0] * d[0] + n[1] * d[1];
                    let tau = (d[0] * d[0] + d[1] * d[1] - ra) / (2.0 * s);
                    if s > 0.0 {
                        hi = hi.min(tau);
                    } else {
                        lo = lo.max(tau);
                    }
                }
                if lo <= hi {
                    want.push(b);
                }
            }
            assert_eq!(nb.of(a), want.as_slice(), "point {a}");
        }
    }

    #[test]
    fn collinear_and_duplicates() {
        let pts: Vec<[f64; 2]> = (0..5).map(|i| [i as f64, 0.0]).collect();
        let nb = delaunay_neighbors(&pts).unwrap();
        assert_eq!(nb.of(2), &[1, 3]);
        assert!(matches!(
            delaunay_neighbors(&[[0.0, 0.0], [1.0, 0.0], [0.0, 0.0]]),
            Err(AnalysisError::DuplicatePoint {
                argument: "positions",
                first: 0,
                second: 2
            })
        ));
    }
}
