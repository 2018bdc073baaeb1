//! Small 2D tensor algebra, principal values, and the specimen boundary (walls or a box).

use crate::error::{AnalysisError, Result};
use crate::validate;

/// A 2x2 tensor, row-major: `t[i][j]` is the `ij` component (`t[0][1]` = `xy`).
pub type Mat2 = [[f64; 2]; 2];

/// The zero tensor.
pub const ZERO2: Mat2 = [[0.0; 2]; 2];

/// `a ⊗ b` (`[i][j] = a_i b_j`).
#[inline]
pub fn outer(a: [f64; 2], b: [f64; 2]) -> Mat2 {
    [[a[0] * b[0], a[0] * b[1]], [a[1] * b[0], a[1] * b[1]]]
}

/// `a + b`.
#[inline]
pub fn add(a: Mat2, b: Mat2) -> Mat2 {
    [
        [a[0][0] + b[0][0], a[0][1] + b[0][1]],
        [a[1][0] + b[1][0], a[1][1] + b[1][1]],
    ]
}

/// `s * a`.
#[inline]
pub fn scale(a: Mat2, s: f64) -> Mat2 {
    [[a[0][0] * s, a[0][1] * s], [a[1][0] * s, a[1][1] * s]]
}

/// Symmetric part `(a + a^T)/2`.
#[inline]
pub fn sym(a: Mat2) -> Mat2 {
    let o = 0.5 * (a[0][1] + a[1][0]);
    [[a[0][0], o], [o, a[1][1]]]
}

/// The antisymmetric part's single component `(a_xy - a_yx)/2`
/// (the part itself is `[[0, w], [-w, 0]]`).
#[inline]
pub fn skew(a: Mat2) -> f64 {
    0.5 * (a[0][1] - a[1][0])
}

/// The sign flip between the code's tension-positive tensors and the reported
/// compression-positive values (SPEC §0). Named so every conversion is visible.
#[inline]
pub fn to_compression_positive(tension_positive: Mat2) -> Mat2 {
    scale(tension_positive, -1.0)
}

/// Principal values of a tensor's symmetric part, **compression-positive** (SPEC §0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Principal {
    /// Major (most compressive) principal stress `sigma_1` [Pa]; `sigma_1 >= sigma_3`.
    pub sigma1: f64,
    /// Minor principal stress `sigma_3` [Pa].
    pub sigma3: f64,
    /// Direction of `sigma_1` as an angle from +x, radians in `[0, pi)`.
    pub angle1: f64,
}

impl Principal {
    /// Unit vector along the major principal direction.
    pub fn direction1(&self) -> [f64; 2] {
        [self.angle1.cos(), self.angle1.sin()]
    }
    /// Mean stress `p = (sigma_1 + sigma_3)/2` [Pa] (the 2D mean of the in-plane principals).
    pub fn p(&self) -> f64 {
        0.5 * (self.sigma1 + self.sigma3)
    }
    /// Deviator `q = sigma_1 - sigma_3` [Pa] (the biaxial-test convention of the paper).
    pub fn q(&self) -> f64 {
        self.sigma1 - self.sigma3
    }
}

/// Principal values and major direction of a **tension-positive** stress tensor, reported
/// compression-positive: the tensor is converted with [`to_compression_positive`] and the
/// larger eigenvalue of its symmetric part is `sigma_1`.
pub fn principal_stress(tension_positive: Mat2) -> Principal {
    let c = sym(to_compression_positive(tension_positive));
    let (a, b, d) = (c[0][0], c[0][1], c[1][1]);
    let m = 0.5 * (a + d);
    let r = (0.5 * (a - d)).hypot(b);
    let mut angle = 0.5 * (2.0 * b).atan2(a - d);
    if angle < 0.0 {
        angle += std::f64::consts::PI;
    }
    if angle >= std::f64::consts::PI {
        angle -= std::f64::consts::PI;
    }
    Principal {
        sigma1: m + r,
        sigma3: m - r,
        angle1: angle,
    }
}

/// A straight rigid wall: the infinite line through `point` with unit `normal`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// Any point on the wall line [m].
    pub point: [f64; 2],
    /// Normal to the wall (normalised on use; need not point inward).
    pub normal: [f64; 2],
}

/// The specimen's boundary, used to flag particles near walls and to fit averaging circles.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum Boundary {
    /// No walls (periodic, image or free data): nothing is flagged for a wall.
    #[default]
    None,
    /// An axis-aligned box `[min, max]` (the four walls of a biaxial test) [m].
    Box {
        /// Lower-left corner [m].
        min: [f64; 2],
        /// Upper-right corner [m].
        max: [f64; 2],
    },
    /// Any set of straight walls.
    Walls(Vec<Wall>),
}

impl Boundary {
    /// Check the geometry: finite numbers, a box with `max > min`, walls with non-zero normals.
    pub fn validate(&self) -> Result<()> {
        match self {
            Boundary::None => Ok(()),
            Boundary::Box { min, max } => {
                validate::finite_points("boundary", &[*min, *max])?;
                if !(max[0] > min[0] && max[1] > min[1]) {
                    return Err(AnalysisError::InvalidParameter {
                        argument: "boundary",
                        reason: format!("box max {max:?} must exceed min {min:?} in x and y"),
                    });
                }
                Ok(())
            }
            Boundary::Walls(walls) => {
                for (index, w) in walls.iter().enumerate() {
                    if !(w.point.iter().chain(&w.normal).all(|v| v.is_finite())) {
                        return Err(AnalysisError::NonFinite {
                            argument: "boundary",
                            index,
                        });
                    }
                    if w.normal[0].hypot(w.normal[1]) == 0.0 {
                        return Err(AnalysisError::InvalidParameter {
                            argument: "boundary",
                            reason: format!("wall {index} has a zero normal"),
                        });
                    }
                }
                Ok(())
            }
        }
    }

    /// Distance [m] from `x` to the nearest wall, `+inf` for [`Boundary::None`].
    /// For a box, points outside count as distance 0.
    pub fn distance(&self, x: [f64; 2]) -> f64 {
        match self {
            Boundary::None => f64::INFINITY,
            Boundary::Box { min, max } => {
                let d = (x[0] - min[0])
                    .min(max[0] - x[0])
                    .min(x[1] - min[1])
                    .min(max[1] - x[1]);
                d.max(0.0)
            }
            Boundary::Walls(walls) => walls
                .iter()
                .map(|w| {
                    let n = w.normal[0].hypot(w.normal[1]);
                    ((x[0] - w.point[0]) * w.normal[0] + (x[1] - w.point[1]) * w.normal[1]).abs()
                        / n
                })
                .fold(f64::INFINITY, f64::min),
        }
    }
}

/// Axis-aligned bounding box `(min, max)` of a non-empty point set.
pub(crate) fn bounding_box(points: &[[f64; 2]]) -> ([f64; 2], [f64; 2]) {
    let mut lo = [f64::INFINITY; 2];
    let mut hi = [f64::NEG_INFINITY; 2];
    for p in points {
        for k in 0..2 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn principal_of_rotated_uniaxial_compression() {
        // Compression of 3 Pa along 30 degrees plus 1 Pa along 120 degrees, tension-positive.
        let t = 30f64.to_radians();
        let e1 = [t.cos(), t.sin()];
        let e2 = [-t.sin(), t.cos()];
        let s = add(scale(outer(e1, e1), -3.0), scale(outer(e2, e2), -1.0));
        let p = principal_stress(s);
        assert!((p.sigma1 - 3.0).abs() < 1e-14 && (p.sigma3 - 1.0).abs() < 1e-14);
        assert!((p.angle1 - t).abs() < 1e-14, "angle {}", p.angle1);
        assert!((p.p() - 2.0).abs() < 1e-14 && (p.q() - 2.0).abs() < 1e-14);
    }

    #[test]
    fn wall_distances() {
        let b = Boundary::Box {
            min: [0.0, 0.0],
            max: [2.0, 1.0],
        };
        assert_eq!(b.distance([0.5, 0.25]), 0.25);
        let w = Boundary::Walls(vec![Wall {
            point: [0.0, 1.0],
            normal: [0.0, -3.0],
        }]);
        assert!((w.distance([5.0, 0.25]) - 0.75).abs() < 1e-15);
        assert!(
            Boundary::Box {
                min: [0.0, 0.0],
                max: [0.0, 1.0]
            }
            .validate()
            .is_err()
        );
    }
}
