//! Particle strain from a best-fit deformation gradient over neighbours fixed in the reference (SPEC §3).

use rayon::prelude::*;

use crate::error::{AnalysisError, Result};
use crate::geometry::Mat2;
use crate::neighbors::{Neighborhoods, knn_periodic};
use crate::periodic::PeriodicBox;
use crate::validate;

/// Parameters of the particle-strain fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StrainParams {
    /// A neighbourhood is degenerate when `det(A) <= tol * tr(A)^2`, with
    /// `A = sum b0 (x) b0` (dimensionless). `det/tr^2` is `l1*l2/(l1+l2)^2` for the
    /// eigenvalues of `A`: 1/4 for an isotropic shell, 0 for collinear neighbours. Default
    /// 1e-10: exactly collinear shells give ~1e-16 from rounding, while any shell with a
    /// spread of 1e-5 of its size across the line still fits.
    pub degeneracy_tolerance: f64,
}

impl Default for StrainParams {
    fn default() -> Self {
        Self {
            degeneracy_tolerance: 1e-10,
        }
    }
}

impl StrainParams {
    /// Checks every field ([`particle_strain`] calls it): `degeneracy_tolerance` in
    /// `[0, 0.25)` (`det/tr^2` never exceeds 1/4, so a larger tolerance flags every
    /// shell); the error names the field.
    pub fn validate(&self) -> Result<()> {
        let tol = self.degeneracy_tolerance;
        if !(0.0..0.25).contains(&tol) {
            return Err(AnalysisError::InvalidParameter {
                argument: "degeneracy_tolerance",
                reason: format!("{tol} must lie in [0, 0.25)"),
            });
        }
        Ok(())
    }

    /// Checks the neighbour count of a fit's shell, `n_neighbors >= 2` (one neighbour
    /// gives one branch vector, never a 2D fit), as [`incremental_strain`] and the
    /// callers choosing the rows of [`particle_strain`] take it; the error names
    /// `n_neighbors`.
    pub fn validate_n_neighbors(n_neighbors: usize) -> Result<()> {
        if n_neighbors < 2 {
            return Err(AnalysisError::InvalidParameter {
                argument: "n_neighbors",
                reason: format!("{n_neighbors} given; a 2D fit needs at least 2"),
            });
        }
        Ok(())
    }
}

/// Per-particle strain measures; every entry of a degenerate particle is NaN.
/// Strains are tension-positive (extension > 0).
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleStrain {
    /// Best-fit deformation gradient `F = (sum b (x) b0)(sum b0 (x) b0)^-1`.
    pub deformation_gradient: Vec<Mat2>,
    /// Small strain `eps = sym(F - I)`.
    pub small_strain: Vec<Mat2>,
    /// Rotation angle of the polar decomposition `F = R U`, `atan2(F_yx - F_xy, F_xx + F_yy)`
    /// [rad], counter-clockwise positive; equals the infinitesimal rotation
    /// `(F_yx - F_xy)/2` to first order.
    pub rotation: Vec<f64>,
    /// Green–Lagrange strain `E = (F^T F - I)/2`.
    pub green_lagrange: Vec<Mat2>,
    /// Volumetric strain `tr(eps)`.
    pub volumetric: Vec<f64>,
    /// Maximum shear strain `eps_1 - eps_2` (principal values of `eps`), >= 0.
    pub max_shear: Vec<f64>,
    /// Non-affine residual `D2min = sum_j |b_j - F b0_j|^2` [m^2].
    pub d2min: Vec<f64>,
    /// Fewer than two neighbours or collinear neighbours: the fit is undefined.
    pub degenerate: Vec<bool>,
}

impl ParticleStrain {
    fn with_capacity(n: usize) -> Self {
        Self {
            deformation_gradient: Vec::with_capacity(n),
            small_strain: Vec::with_capacity(n),
            rotation: Vec::with_capacity(n),
            green_lagrange: Vec::with_capacity(n),
            volumetric: Vec::with_capacity(n),
            max_shear: Vec::with_capacity(n),
            d2min: Vec::with_capacity(n),
            degenerate: Vec::with_capacity(n),
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.degenerate.len()
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// One particle's fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LocalStrain {
    /// Deformation gradient.
    pub f: Mat2,
    /// `D2min` [m^2].
    pub d2min: f64,
}

/// Best-fit `F` and `D2min` from reference branch vectors `b0` and current ones `b`
/// (same length). `None` when the neighbourhood is degenerate (see
/// [`StrainParams::degeneracy_tolerance`]).
pub fn best_fit_deformation(
    b0: &[[f64; 2]],
    b: &[[f64; 2]],
    tolerance: f64,
) -> Option<LocalStrain> {
    if b0.len() < 2 || b0.len() != b.len() {
        return None;
    }
    let (mut a00, mut a01, mut a11) = (0.0, 0.0, 0.0);
    let (mut c00, mut c01, mut c10, mut c11) = (0.0, 0.0, 0.0, 0.0);
    for (p, q) in b0.iter().zip(b) {
        a00 += p[0] * p[0];
        a01 += p[0] * p[1];
        a11 += p[1] * p[1];
        c00 += q[0] * p[0];
        c01 += q[0] * p[1];
        c10 += q[1] * p[0];
        c11 += q[1] * p[1];
    }
    let det = a00 * a11 - a01 * a01;
    let tr = a00 + a11;
    if !det.is_finite() || det <= tolerance * tr * tr {
        return None;
    }
    // A^-1 = [[a11, -a01], [-a01, a00]] / det; F = C A^-1.
    let (i00, i01, i11) = (a11 / det, -a01 / det, a00 / det);
    let f = [
        [c00 * i00 + c01 * i01, c00 * i01 + c01 * i11],
        [c10 * i00 + c11 * i01, c10 * i01 + c11 * i11],
    ];
    let mut d2min = 0.0;
    for (p, q) in b0.iter().zip(b) {
        let rx = q[0] - (f[0][0] * p[0] + f[0][1] * p[1]);
        let ry = q[1] - (f[1][0] * p[0] + f[1][1] * p[1]);
        d2min += rx * rx + ry * ry;
    }
    Some(LocalStrain { f, d2min })
}

struct Measures {
    f: Mat2,
    eps: Mat2,
    rot: f64,
    gl: Mat2,
    vol: f64,
    shear: f64,
    d2min: f64,
    degenerate: bool,
}

fn measures(local: Option<LocalStrain>) -> Measures {
    let Some(LocalStrain { f, d2min }) = local else {
        let nan2 = [[f64::NAN; 2]; 2];
        return Measures {
            f: nan2,
            eps: nan2,
            rot: f64::NAN,
            gl: nan2,
            vol: f64::NAN,
            shear: f64::NAN,
            d2min: f64::NAN,
            degenerate: true,
        };
    };
    let exx = f[0][0] - 1.0;
    let eyy = f[1][1] - 1.0;
    let exy = 0.5 * (f[0][1] + f[1][0]);
    let eps = [[exx, exy], [exy, eyy]];
    // F^T F: [i][j] = sum_k F_ki F_kj.
    let c00 = f[0][0] * f[0][0] + f[1][0] * f[1][0];
    let c01 = f[0][0] * f[0][1] + f[1][0] * f[1][1];
    let c11 = f[0][1] * f[0][1] + f[1][1] * f[1][1];
    let gl = [
        [0.5 * (c00 - 1.0), 0.5 * c01],
        [0.5 * c01, 0.5 * (c11 - 1.0)],
    ];
    Measures {
        f,
        eps,
        rot: (f[1][0] - f[0][1]).atan2(f[0][0] + f[1][1]),
        gl,
        vol: exx + eyy,
        shear: 2.0 * (0.5 * (exx - eyy)).hypot(exy),
        d2min,
        degenerate: false,
    }
}

/// Strain of every particle between `reference` and `current` positions [m], fitting over
/// the neighbour ids `neighbors` chosen in the reference (e.g. `k_nearest(reference, 6)`
/// or the reference contacts). Degenerate particles get NaN in every field and the flag;
/// they never make the call fail.
/// Coincident particles are not an error here: a zero branch vector adds nothing to the
/// fit (a shell left without two independent directions is degenerate).
pub fn particle_strain(
    reference: &[[f64; 2]],
    current: &[[f64; 2]],
    neighbors: &Neighborhoods,
    params: &StrainParams,
) -> Result<ParticleStrain> {
    let open = PeriodicBox::default();
    particle_strain_periodic(reference, current, neighbors, params, &open, &open)
}

/// [`particle_strain`] in periodic boxes: the branch vectors are minimum images,
/// `b0_j = X_j - X_p` in `reference_box` and `b_j = x_j - x_p` in `current_box` (the box
/// deforms with the specimen: an affine map `F` of a periodic packing scales the box by
/// `F`'s diagonal), so neighbourhoods that cross a side fit as any other, whichever
/// images (wrapped or not) the positions are given as. Take the neighbours with
/// [`crate::k_nearest_periodic`] in the reference. Without a periodic axis the result is
/// [`particle_strain`]'s, bit for bit.
///
/// Errors as [`particle_strain`], an invalid box (`reference_box` or `current_box`), and
/// boxes periodic along different axes.
pub fn particle_strain_periodic(
    reference: &[[f64; 2]],
    current: &[[f64; 2]],
    neighbors: &Neighborhoods,
    params: &StrainParams,
    reference_box: &PeriodicBox,
    current_box: &PeriodicBox,
) -> Result<ParticleStrain> {
    check_boxes(reference_box, current_box)?;
    let n = reference.len();
    validate::same_len("current", current.len(), "reference", n)?;
    validate::same_len("neighbors", neighbors.len(), "reference", n)?;
    validate::finite_points("reference", reference)?;
    validate::finite_points("current", current)?;
    validate::indices_below("neighbors", neighbors.indices(), n)?;
    params.validate()?;
    let tol = params.degeneracy_tolerance;
    let per: Vec<Measures> = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map_init(
            || (Vec::new(), Vec::new()),
            |(b0, b): &mut (Vec<[f64; 2]>, Vec<[f64; 2]>), p| {
                b0.clear();
                b.clear();
                let (x0, x) = (reference[p], current[p]);
                for &j in neighbors.of(p) {
                    b0.push(reference_box.delta(x0, reference[j]));
                    b.push(current_box.delta(x, current[j]));
                }
                measures(best_fit_deformation(b0, b, tol))
            },
        )
        .collect();
    let mut out = ParticleStrain::with_capacity(n);
    for m in per {
        out.deformation_gradient.push(m.f);
        out.small_strain.push(m.eps);
        out.rotation.push(m.rot);
        out.green_lagrange.push(m.gl);
        out.volumetric.push(m.vol);
        out.max_shear.push(m.shear);
        out.d2min.push(m.d2min);
        out.degenerate.push(m.degenerate);
    }
    Ok(out)
}

fn check_boxes(reference_box: &PeriodicBox, current_box: &PeriodicBox) -> Result<()> {
    let named = |argument: &'static str, b: &PeriodicBox| {
        b.validate().map_err(|e| match e {
            AnalysisError::InvalidParameter { reason, .. } => {
                AnalysisError::InvalidParameter { argument, reason }
            }
            other => other,
        })
    };
    named("reference_box", reference_box)?;
    named("current_box", current_box)?;
    if reference_box.x.is_some() != current_box.x.is_some()
        || reference_box.y.is_some() != current_box.y.is_some()
    {
        return Err(AnalysisError::InvalidParameter {
            argument: "current_box",
            reason: format!(
                "periodic along other axes than `reference_box` ({current_box:?} against \
                 {reference_box:?})"
            ),
        });
    }
    Ok(())
}

/// Incremental strain between consecutive snapshots: entry `s` is the strain from
/// `snapshots[s]` to `snapshots[s + 1]`, with each particle's `n_neighbors` nearest chosen
/// afresh in `snapshots[s]` (the reference of that increment).
pub fn incremental_strain(
    snapshots: &[&[[f64; 2]]],
    n_neighbors: usize,
    params: &StrainParams,
) -> Result<Vec<ParticleStrain>> {
    let open = vec![PeriodicBox::default(); snapshots.len()];
    incremental_strain_periodic(snapshots, &open, n_neighbors, params)
}

/// [`incremental_strain`] in periodic boxes: `boxes[s]` is the box of `snapshots[s]`; the
/// neighbours are the nearest images ([`crate::k_nearest_periodic`]) and the fit is
/// [`particle_strain_periodic`]. Without a periodic axis the result is
/// [`incremental_strain`]'s, bit for bit.
pub fn incremental_strain_periodic(
    snapshots: &[&[[f64; 2]]],
    boxes: &[PeriodicBox],
    n_neighbors: usize,
    params: &StrainParams,
) -> Result<Vec<ParticleStrain>> {
    params.validate()?;
    StrainParams::validate_n_neighbors(n_neighbors)?;
    validate::same_len("boxes", boxes.len(), "snapshots", snapshots.len())?;
    if snapshots.len() < 2 {
        return Err(AnalysisError::InvalidParameter {
            argument: "snapshots",
            reason: format!("{} given; an increment needs two", snapshots.len()),
        });
    }
    let n = snapshots[0].len();
    for s in snapshots.iter().skip(1) {
        validate::same_len("snapshots", s.len(), "snapshots[0]", n)?;
    }
    snapshots
        .windows(2)
        .zip(boxes.windows(2))
        .map(|(w, b)| {
            let nb = knn_periodic(w[0], n_neighbors, "k", &b[0]).map_err(|e| match e {
                AnalysisError::TooFewPoints { k, n, .. } => AnalysisError::TooFewPoints {
                    argument: "n_neighbors",
                    k,
                    n,
                },
                other => other,
            })?;
            particle_strain_periodic(w[0], w[1], &nb, params, &b[0], &b[1])
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_validate_names_each_bad_field() {
        assert_eq!(StrainParams::default().validate(), Ok(()));
        for degeneracy_tolerance in [-1e-12, 0.25, 1.0, f64::NAN, f64::INFINITY] {
            let p = StrainParams {
                degeneracy_tolerance,
            };
            assert!(
                matches!(
                    p.validate(),
                    Err(AnalysisError::InvalidParameter {
                        argument: "degeneracy_tolerance",
                        ..
                    })
                ),
                "{p:?}"
            );
        }
        assert_eq!(StrainParams::validate_n_neighbors(2), Ok(()));
        assert_eq!(StrainParams::validate_n_neighbors(6), Ok(()));
        for n in [0, 1] {
            assert!(matches!(
                StrainParams::validate_n_neighbors(n),
                Err(AnalysisError::InvalidParameter {
                    argument: "n_neighbors",
                    ..
                })
            ));
        }
    }

    #[test]
    fn exact_on_a_hand_map() {
        let b0 = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.5]];
        let f = [[1.1, 0.2], [-0.05, 0.9]];
        let b: Vec<[f64; 2]> = b0
            .iter()
            .map(|p| {
                [
                    f[0][0] * p[0] + f[0][1] * p[1],
                    f[1][0] * p[0] + f[1][1] * p[1],
                ]
            })
            .collect();
        let got = best_fit_deformation(&b0, &b, 1e-10).unwrap();
        for (row, want) in got.f.iter().zip(&f) {
            for (g, w) in row.iter().zip(want) {
                assert!((g - w).abs() < 1e-14);
            }
        }
        assert!(got.d2min < 1e-28);
        // Two neighbours on a line through the centre, and a single neighbour: degenerate.
        assert!(
            best_fit_deformation(
                &[[1.0, 1.0], [-2.0, -2.0]],
                &[[1.0, 1.0], [-2.0, -2.0]],
                1e-10
            )
            .is_none()
        );
        assert!(best_fit_deformation(&[[1.0, 0.0]], &[[1.0, 0.0]], 1e-10).is_none());
    }

    #[test]
    fn measures_of_pure_shear_and_rotation() {
        let m = measures(Some(LocalStrain {
            f: [[1.01, 0.0], [0.0, 0.99]],
            d2min: 0.0,
        }));
        assert!((m.shear - 0.02).abs() < 1e-15 && m.vol.abs() < 1e-15);
        let t: f64 = 0.3;
        let m = measures(Some(LocalStrain {
            f: [[t.cos(), -t.sin()], [t.sin(), t.cos()]],
            d2min: 0.0,
        }));
        assert!((m.rot - t).abs() < 1e-15);
        // Green–Lagrange of a rigid rotation is zero.
        assert!(m.gl.iter().flatten().all(|v| v.abs() < 1e-15));
    }
}
