//! Consistency of the heterogeneity and strain maps: Pearson and Spearman correlation per particle and on a grid of cells.

use crate::error::{AnalysisError, Result};
use crate::validate;

/// Pearson and Spearman (rank) correlation of two fields.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Correlation {
    /// Pearson's linear correlation coefficient.
    pub pearson: f64,
    /// Spearman's rank correlation (Pearson of the ranks, ties given their mean rank).
    pub spearman: f64,
    /// Number of pairs used.
    pub n: usize,
}

fn pearson_of(a: &[f64], b: &[f64], arg_a: &'static str, arg_b: &'static str) -> Result<f64> {
    let n = a.len() as f64;
    let ma = a.iter().sum::<f64>() / n;
    let mb = b.iter().sum::<f64>() / n;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    if saa == 0.0 {
        return Err(AnalysisError::ZeroVariance {
            argument: arg_a,
            count: a.len(),
        });
    }
    if sbb == 0.0 {
        return Err(AnalysisError::ZeroVariance {
            argument: arg_b,
            count: b.len(),
        });
    }
    Ok((sab / (saa.sqrt() * sbb.sqrt())).clamp(-1.0, 1.0))
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&i, &j| v[i].total_cmp(&v[j]).then(i.cmp(&j)));
    let mut r = vec![0.0; v.len()];
    let mut s = 0;
    while s < order.len() {
        let mut e = s;
        while e + 1 < order.len() && v[order[e + 1]] == v[order[s]] {
            e += 1;
        }
        let mean_rank = 0.5 * (s + e) as f64 + 1.0;
        for &i in &order[s..=e] {
            r[i] = mean_rank;
        }
        s = e + 1;
    }
    r
}

/// Correlation of `a` and `b` over the pairs where both are finite and `include` (when
/// given) is true. Needs at least 3 pairs and variation in both.
pub fn correlation(a: &[f64], b: &[f64], include: Option<&[bool]>) -> Result<Correlation> {
    validate::same_len("b", b.len(), "a", a.len())?;
    if let Some(m) = include {
        validate::same_len("include", m.len(), "a", a.len())?;
    }
    let idx: Vec<usize> = (0..a.len())
        .filter(|&i| a[i].is_finite() && b[i].is_finite() && include.is_none_or(|m| m[i]))
        .collect();
    if idx.len() < 3 {
        return Err(AnalysisError::EmptyRegion {
            argument: "include",
            what: "set of 3 finite pairs",
        });
    }
    let x: Vec<f64> = idx.iter().map(|&i| a[i]).collect();
    let y: Vec<f64> = idx.iter().map(|&i| b[i]).collect();
    let pearson = pearson_of(&x, &y, "a", "b")?;
    let spearman = pearson_of(&ranks(&x), &ranks(&y), "a", "b")?;
    Ok(Correlation {
        pearson,
        spearman,
        n: idx.len(),
    })
}

/// A rectangular grid of `nx` x `ny` equal cells over `[min, max]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellGrid {
    /// Lower-left corner [m].
    pub min: [f64; 2],
    /// Upper-right corner [m].
    pub max: [f64; 2],
    /// Cells along x (>= 1).
    pub nx: usize,
    /// Cells along y (>= 1).
    pub ny: usize,
    /// Cells with fewer particles are left out (>= 1). A cell mean over one or two
    /// particles is as noisy as the particle values it should smooth.
    pub min_count: usize,
}

impl CellGrid {
    /// Cells along x by default (Python's `Consistency(nx=...)`) [choice].
    pub const DEFAULT_NX: usize = 10;
    /// Cells along y by default [choice].
    pub const DEFAULT_NY: usize = 15;
    /// Fewest particles of a counted cell by default: a mean over one or two particles
    /// is as noisy as the values it should smooth.
    pub const DEFAULT_MIN_COUNT: usize = 3;

    /// Cells of side close to `cell` [m] covering the box, with `min_count`
    /// [`DEFAULT_MIN_COUNT`](Self::DEFAULT_MIN_COUNT). A `cell` that is not finite and
    /// positive gives `nx = ny = 0`, which every analysis taking the grid rejects with
    /// [`AnalysisError::InvalidParameter`] on `nx`.
    pub fn with_cell_size(min: [f64; 2], max: [f64; 2], cell: f64) -> Self {
        let count = |extent: f64| {
            if cell.is_finite() && cell > 0.0 {
                ((extent / cell).round() as usize).max(1)
            } else {
                0
            }
        };
        let (nx, ny) = (count(max[0] - min[0]), count(max[1] - min[1]));
        Self {
            min,
            max,
            nx,
            ny,
            min_count: Self::DEFAULT_MIN_COUNT,
        }
    }

    /// Checks every field that needs no particle (the analyses taking the grid call
    /// it): the box finite with `max > min` (errors on `grid`), `nx`, `ny` and
    /// `min_count` at least 1 (errors naming the field).
    pub fn validate(&self) -> Result<()> {
        validate::finite_points("grid", &[self.min, self.max])?;
        if !(self.max[0] > self.min[0] && self.max[1] > self.min[1]) {
            return Err(AnalysisError::InvalidParameter {
                argument: "grid",
                reason: format!("{self:?}: need max > min"),
            });
        }
        for (argument, v) in [
            ("nx", self.nx),
            ("ny", self.ny),
            ("min_count", self.min_count),
        ] {
            if v == 0 {
                return Err(AnalysisError::InvalidParameter {
                    argument,
                    reason: "0 given; need at least 1".into(),
                });
            }
        }
        Ok(())
    }

    /// [`validate`](Self::validate), and that the grid has no more cells than there are
    /// `n_particles`: a cell needs at least `min_count >= 1` particles to hold a mean, so
    /// such a grid is mostly empty — and an absurd cell count (a cell size of 1e-300 m)
    /// would otherwise overflow `nx * ny` or exhaust memory instead of returning an error.
    fn validate_for(&self, n_particles: usize) -> Result<()> {
        self.validate()?;
        match self.nx.checked_mul(self.ny) {
            Some(cells) if cells <= n_particles => Ok(()),
            _ => Err(AnalysisError::InvalidParameter {
                argument: "grid",
                reason: format!(
                    "{} x {} cells for {n_particles} particles: need at most one cell per particle",
                    self.nx, self.ny
                ),
            }),
        }
    }

    /// Cell index `iy * nx + ix` of a point, `None` outside the box.
    pub fn cell_of(&self, x: [f64; 2]) -> Option<usize> {
        if x[0] < self.min[0] || x[0] > self.max[0] || x[1] < self.min[1] || x[1] > self.max[1] {
            return None;
        }
        let fx = (x[0] - self.min[0]) / (self.max[0] - self.min[0]) * self.nx as f64;
        let fy = (x[1] - self.min[1]) / (self.max[1] - self.min[1]) * self.ny as f64;
        Some((fy as usize).min(self.ny - 1) * self.nx + (fx as usize).min(self.nx - 1))
    }
}

/// Cell means of a per-particle field.
#[derive(Debug, Clone, PartialEq)]
pub struct CoarseField {
    /// Mean per cell (`iy * nx + ix`); NaN for cells with fewer than `min_count` particles.
    pub mean: Vec<f64>,
    /// Particles per cell.
    pub count: Vec<usize>,
}

/// Mean of `values` per cell over the particles with finite values and `include` true.
pub fn coarse_grain(
    positions: &[[f64; 2]],
    values: &[f64],
    include: Option<&[bool]>,
    grid: &CellGrid,
) -> Result<CoarseField> {
    validate::same_len("values", values.len(), "positions", positions.len())?;
    validate::finite_points("positions", positions)?;
    if let Some(m) = include {
        validate::same_len("include", m.len(), "positions", positions.len())?;
    }
    grid.validate_for(positions.len())?;
    let nc = grid.nx * grid.ny;
    let mut sum = vec![0.0; nc];
    let mut count = vec![0usize; nc];
    for (i, x) in positions.iter().enumerate() {
        if !values[i].is_finite() || include.is_some_and(|m| !m[i]) {
            continue;
        }
        if let Some(c) = grid.cell_of(*x) {
            sum[c] += values[i];
            count[c] += 1;
        }
    }
    let mean = sum
        .iter()
        .zip(&count)
        .map(|(s, &c)| {
            if c >= grid.min_count {
                s / c as f64
            } else {
                f64::NAN
            }
        })
        .collect();
    Ok(CoarseField { mean, count })
}

/// Heterogeneity–strain consistency of one snapshot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Consistency {
    /// Correlation over particles.
    pub per_particle: Correlation,
    /// Correlation of the cell means (cells where both fields have `min_count` particles).
    pub coarse: Correlation,
}

/// Correlate a heterogeneity map (`h_r` or `h_t`) with a strain map (e.g. max shear) per
/// particle and coarse-grained on `grid`, over particles where both are finite and
/// `include` is true.
pub fn heterogeneity_strain_consistency(
    positions: &[[f64; 2]],
    heterogeneity: &[f64],
    strain: &[f64],
    include: Option<&[bool]>,
    grid: &CellGrid,
) -> Result<Consistency> {
    validate::same_len(
        "heterogeneity",
        heterogeneity.len(),
        "positions",
        positions.len(),
    )?;
    validate::same_len("strain", strain.len(), "positions", positions.len())?;
    grid.validate()?;
    let per_particle = correlation(heterogeneity, strain, include)
        .map_err(|e| rename(e, "heterogeneity", "strain"))?;
    // Both fields averaged over the same particles.
    let both: Vec<bool> = (0..positions.len())
        .map(|i| {
            heterogeneity[i].is_finite() && strain[i].is_finite() && include.is_none_or(|m| m[i])
        })
        .collect();
    let ch = coarse_grain(positions, heterogeneity, Some(&both), grid)?;
    let cs = coarse_grain(positions, strain, Some(&both), grid)?;
    let coarse = correlation(&ch.mean, &cs.mean, None).map_err(|e| match e {
        AnalysisError::EmptyRegion { .. } => AnalysisError::EmptyRegion {
            argument: "grid",
            what: "set of 3 filled cells",
        },
        other => rename(other, "heterogeneity", "strain"),
    })?;
    Ok(Consistency {
        per_particle,
        coarse,
    })
}

fn rename(e: AnalysisError, a: &'static str, b: &'static str) -> AnalysisError {
    match e {
        AnalysisError::ZeroVariance {
            argument: "a",
            count,
        } => AnalysisError::ZeroVariance { argument: a, count },
        AnalysisError::ZeroVariance {
            argument: "b",
            count,
        } => AnalysisError::ZeroVariance { argument: b, count },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spearman_with_ties_and_monotone_map() {
        let a = [1.0, 2.0, 2.0, 3.0, 10.0];
        let b: Vec<f64> = a.iter().map(|v: &f64| v.powi(3)).collect();
        let c = correlation(&a, &b, None).unwrap();
        assert!((c.spearman - 1.0).abs() < 1e-15);
        assert!(c.pearson < 0.999 && c.pearson > 0.9);
        assert_eq!(ranks(&a), vec![1.0, 2.5, 2.5, 4.0, 5.0]);
        assert!(matches!(
            correlation(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0], None),
            Err(AnalysisError::ZeroVariance { argument: "a", .. })
        ));
        assert!(matches!(
            correlation(&[1.0, 2.0], &[1.0, 2.0, 3.0], None),
            Err(AnalysisError::LengthMismatch { argument: "b", .. })
        ));
    }

    /// A zero, negative, NaN or vanishing cell size is a typed error: on `nx` (no cell),
    /// or on `grid` (more cells than particles). Before,
    /// `with_cell_size(.., 0.0)` made `nx = ny = usize::MAX`, and `nx * ny` overflowed (a
    /// panic with overflow checks, else a wrong cell count and an out-of-range index); a
    /// NaN or negative size silently gave one cell.
    #[test]
    fn bad_cell_sizes_are_errors_not_panics() {
        let pos: Vec<[f64; 2]> = (0..50)
            .map(|i| [(i % 10) as f64, (i / 10) as f64])
            .collect();
        let v: Vec<f64> = (0..50).map(|i| i as f64).collect();
        for cell in [0.0, -1.0, f64::NAN, f64::INFINITY, 1e-300] {
            let g = CellGrid::with_cell_size([0.0, 0.0], [10.0, 5.0], cell);
            assert!(
                matches!(
                    coarse_grain(&pos, &v, None, &g),
                    Err(AnalysisError::InvalidParameter {
                        argument: "nx" | "grid",
                        ..
                    })
                ),
                "cell {cell}"
            );
        }
        // More cells than particles (10 x 10 for 50) is refused; 5 x 5 is fine and each
        // cell of side 2 x 1 holds exactly the two particles at (2i, j), (2i + 1, j).
        let fine = CellGrid::with_cell_size([0.0, 0.0], [10.0, 5.0], 0.5);
        assert!(coarse_grain(&pos, &v, None, &fine).is_err());
        let g = CellGrid {
            min: [0.0, 0.0],
            max: [10.0, 5.0],
            nx: 5,
            ny: 5,
            min_count: 1,
        };
        let c = coarse_grain(&pos, &v, None, &g).unwrap();
        assert!(c.count.iter().all(|&k| k == 2));
        assert_eq!(c.mean[0], 0.5);
        assert_eq!(c.mean[6], 12.5);
    }

    #[test]
    fn grid_validate_names_each_bad_field() {
        let g = CellGrid {
            min: [0.0, 0.0],
            max: [1.0, 2.0],
            nx: CellGrid::DEFAULT_NX,
            ny: CellGrid::DEFAULT_NY,
            min_count: CellGrid::DEFAULT_MIN_COUNT,
        };
        assert_eq!(g.validate(), Ok(()));
        let cases = [
            (CellGrid { nx: 0, ..g }, "nx"),
            (CellGrid { ny: 0, ..g }, "ny"),
            (CellGrid { min_count: 0, ..g }, "min_count"),
            (
                CellGrid {
                    max: [0.0, 2.0],
                    ..g
                },
                "grid",
            ),
            (
                CellGrid {
                    min: [f64::NAN, 0.0],
                    ..g
                },
                "grid",
            ),
        ];
        for (bad, name) in cases {
            assert_eq!(
                bad.validate().map_err(|e| e.argument()),
                Err(name),
                "{bad:?}"
            );
        }
    }
}
