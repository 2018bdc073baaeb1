//! Delaunay neighbours: particles joined by an edge of the Delaunay triangulation of centres.

use spade::{DelaunayTriangulation, HasPosition, Point2, Triangulation};

use super::Neighborhoods;
use crate::error::{AnalysisError, Result};
use crate::periodic::{Padded, PeriodicBox, initial_cutoff};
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
    let tri = triangulate(vertices)?;
    let mut lists: Vec<Vec<usize>> = vec![Vec::new(); n];
    for edge in tri.undirected_edges() {
        let [a, b] = edge.vertices();
        let (a, b) = (a.data().id, b.data().id);
        lists[a].push(b);
        lists[b].push(a);
    }
    Ok(from_lists(lists))
}

fn triangulate(vertices: Vec<Vertex>) -> Result<DelaunayTriangulation<Vertex>> {
    DelaunayTriangulation::<Vertex>::bulk_load_stable(vertices).map_err(|e| {
        AnalysisError::InvalidParameter {
            argument: "positions",
            reason: format!("cannot be triangulated: {e:?}"),
        }
    })
}

/// Delaunay neighbours in a box periodic along **both** axes: the edges of the periodic
/// Delaunay triangulation, each joining a particle to the nearest image of the other,
/// rows sorted ascending. Without a periodic axis the result is [`delaunay_neighbors`]'s.
///
/// How: the wrapped positions padded with their images within a cutoff of the box are
/// triangulated; a triangle at a particle is kept as a periodic Delaunay triangle only
/// when its circumscribed disk lies inside the padded region, so no image left out can
/// fall inside it, and every particle must be surrounded by such triangles (none on the
/// padded hull). Otherwise the cutoff doubles, up to one box length.
///
/// Errors: as [`delaunay_neighbors`] (coincident means coincident images); a box
/// periodic along one axis only (a strip's boundary triangles have circumscribed disks
/// no finite padding bounds: use [`crate::k_nearest_periodic`] or contacts); and a box
/// too small for the packing — a triangle not certified within one box length, or an
/// edge of half a periodic length or more ([`AnalysisError::InvalidParameter`] on
/// `periodic`).
pub fn delaunay_neighbors_periodic(
    positions: &[[f64; 2]],
    periodic: &PeriodicBox,
) -> Result<Neighborhoods> {
    periodic.validate()?;
    if !periodic.is_periodic() {
        return delaunay_neighbors(positions);
    }
    let (Some([x0, x1]), Some([y0, y1])) = (periodic.x, periodic.y) else {
        return Err(AnalysisError::InvalidParameter {
            argument: "periodic",
            reason: "periodic Delaunay neighbours need both axes periodic; use k nearest \
                     or contact neighbours in a strip"
                .into(),
        });
    };
    validate::finite_points("positions", positions)?;
    let wrapped: Vec<[f64; 2]> = positions.iter().map(|&x| periodic.wrap(x)).collect();
    validate::distinct_points("positions", &wrapped)?;
    let n = positions.len();
    let length = periodic.min_length();
    let half = 0.5 * length;
    let mut cutoff = initial_cutoff(positions, periodic, 6).min(length);
    loop {
        let pad = Padded::new(positions, periodic, cutoff);
        let is_home = |s: usize| pad.home[pad.source[s]] == s;
        let vertices: Vec<Vertex> = pad
            .points
            .iter()
            .enumerate()
            .map(|(id, p)| Vertex {
                position: Point2::new(p[0], p[1]),
                id,
            })
            .collect();
        let tri = triangulate(vertices)?;
        // Inside the padded region with a margin of 1e-9 of the cutoff against rounding
        // of the circumcentre.
        let (lo, hi) = (
            [x0 - cutoff * (1.0 - 1e-9), y0 - cutoff * (1.0 - 1e-9)],
            [x1 + cutoff * (1.0 - 1e-9), y1 + cutoff * (1.0 - 1e-9)],
        );
        let mut certified = !tri
            .convex_hull()
            .any(|e| is_home(e.from().data().id) || is_home(e.to().data().id));
        let mut lists: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut longest = (0.0f64, 0usize);
        if certified {
            for face in tri.inner_faces() {
                let ids = face.vertices().map(|v| v.data().id);
                if !ids.iter().any(|&s| is_home(s)) {
                    continue;
                }
                let (c, r2) = face.circumcircle();
                let r = r2.sqrt();
                if !(c.x - r >= lo[0] && c.x + r <= hi[0] && c.y - r >= lo[1] && c.y + r <= hi[1]) {
                    certified = false;
                    break;
                }
                for &u in ids.iter().filter(|&&s| is_home(s)) {
                    for &v in ids.iter().filter(|&&v| v != u) {
                        let (a, b) = (pad.points[u], pad.points[v]);
                        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
                        if len > longest.0 {
                            longest = (len, pad.source[u]);
                        }
                        lists[pad.source[u]].push(pad.source[v]);
                    }
                }
            }
        }
        if certified {
            if longest.0 >= half {
                return Err(AnalysisError::InvalidParameter {
                    argument: "periodic",
                    reason: format!(
                        "too small for Delaunay neighbours: an edge of particle {} is {} m \
                         long, not below half the shortest periodic length ({half} m)",
                        longest.1, longest.0
                    ),
                });
            }
            return Ok(from_lists(lists));
        }
        if cutoff >= length {
            return Err(AnalysisError::InvalidParameter {
                argument: "periodic",
                reason: format!(
                    "too small for Delaunay neighbours: the triangles are not certified \
                     with images within one box length ({length} m)"
                ),
            });
        }
        cutoff = (2.0 * cutoff).min(length);
    }
}

/// Rows sorted ascending without repeats.
fn from_lists(lists: Vec<Vec<usize>>) -> Neighborhoods {
    let n = lists.len();
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0);
    let mut indices = Vec::new();
    for mut l in lists {
        l.sort_unstable();
        l.dedup();
        indices.extend_from_slice(&l);
        offsets.push(indices.len());
    }
    Neighborhoods::from_parts_unchecked(offsets, indices)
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
