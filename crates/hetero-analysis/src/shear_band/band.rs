//! The shear-band mask, its inclination and thickness, the Mohr–Coulomb comparison, and band statistics over snapshots.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use super::modes::{ModeParams, ModeReport, classify_deformation};
use crate::error::{AnalysisError, Result};
use crate::validate;

/// How the band threshold on the maximum shear strain is set.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum BandThreshold {
    /// `mean + k * std` of the selected finite values (population std). SPEC §3 [choice]
    /// default `k = 2`: a Gaussian field without localisation puts 2.3 % of particles
    /// above it, scattered; a band concentrates far more.
    MeanPlusStd(f64),
    /// A fixed strain value (dimensionless).
    Absolute(f64),
    /// From the distribution itself: the split of `max_shear` into two classes, the
    /// band and the background, with the largest between-class variance (Otsu's
    /// method, exact over the sorted values). The default [choice]: on 390-disk
    /// synthetic specimens (tests/modes_and_consistency.rs, which asserts these
    /// figures) it keeps at least 82 % of a band 2 to 4 diameters wide at 93 %
    /// precision or better, where `MeanPlusStd(2)`, its std inflated by the band
    /// itself, keeps under 60 % on average (measured 44 %) and finds no crossing
    /// bands. A field without a band is split too, into scattered halves
    /// that the mode classification finds diffuse. (Split in log space instead, it
    /// took the near-zero strains of a crystalline specimen's rigid blocks for the
    /// background and over half of the particles for the band.)
    #[default]
    Otsu,
}

impl BandThreshold {
    /// Checks the rule's number ([`band_mask`] calls it): an `Absolute` strain finite, a
    /// `MeanPlusStd` factor `k` finite and `>= 0` (below the mean the "band" would be
    /// most of the specimen). The error names `threshold`, the argument of
    /// [`band_mask`] and [`shear_band`].
    pub fn validate(&self) -> Result<()> {
        match *self {
            BandThreshold::Absolute(t) => validate::finite_scalar("threshold", t),
            BandThreshold::MeanPlusStd(k) if !(k.is_finite() && k >= 0.0) => {
                Err(AnalysisError::InvalidParameter {
                    argument: "threshold",
                    reason: format!("the factor k = {k} of mean + k std must be finite and >= 0"),
                })
            }
            BandThreshold::MeanPlusStd(_) | BandThreshold::Otsu => Ok(()),
        }
    }
}

/// Otsu's threshold of the finite `values`: the midpoint of the two sorted values
/// either side of the split with the largest between-class variance `w0 w1 (m0 -
/// m1)^2` (so the mask `v > t` is exactly the upper class). `None` with fewer than
/// two finite values or when all are equal.
pub fn otsu_threshold(values: &[f64]) -> Option<f64> {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.len() < 2 {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let total: f64 = v.iter().sum();
    let mut below = 0.0;
    let mut best: Option<(f64, usize)> = None;
    for k in 1..n {
        below += v[k - 1];
        if v[k] == v[k - 1] {
            // A split between equal values is not a split of the distribution.
            continue;
        }
        let (w0, w1) = (k as f64 / n as f64, (n - k) as f64 / n as f64);
        let (m0, m1) = (below / k as f64, (total - below) / (n - k) as f64);
        let between = w0 * w1 * (m0 - m1) * (m0 - m1);
        if best.is_none_or(|(b, _)| between > b) {
            best = Some((between, k));
        }
    }
    best.map(|(_, k)| 0.5 * (v[k - 1] + v[k]))
}

/// Band mask: particles whose `max_shear` exceeds the threshold. Non-finite values
/// (degenerate strain) and particles with `include[i] == false` are never in the band and
/// do not enter the mean and std. Returns the mask and the threshold value used.
pub fn band_mask(
    max_shear: &[f64],
    include: Option<&[bool]>,
    threshold: BandThreshold,
) -> Result<(Vec<bool>, f64)> {
    if let Some(m) = include {
        validate::same_len("include", m.len(), "max_shear", max_shear.len())?;
    }
    let ok = |i: usize| max_shear[i].is_finite() && include.is_none_or(|m| m[i]);
    // The values the threshold is drawn from: finite and selected, at least one.
    let selected = || {
        let vals: Vec<f64> = (0..max_shear.len())
            .filter(|&i| ok(i))
            .map(|i| max_shear[i])
            .collect();
        if vals.is_empty() {
            return Err(AnalysisError::EmptyRegion {
                argument: "max_shear",
                what: "finite selected value",
            });
        }
        Ok(vals)
    };
    threshold.validate()?;
    let t = match threshold {
        BandThreshold::Absolute(t) => t,
        BandThreshold::Otsu => {
            // No split (one value, or all equal): nothing stands out, no band.
            otsu_threshold(&selected()?).unwrap_or(f64::INFINITY)
        }
        BandThreshold::MeanPlusStd(k) => {
            let vals = selected()?;
            let n = vals.len() as f64;
            let mean = vals.iter().sum::<f64>() / n;
            let var = vals.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
            mean + k * var.sqrt()
        }
    };
    Ok((
        (0..max_shear.len())
            .map(|i| ok(i) && max_shear[i] > t)
            .collect(),
        t,
    ))
}

/// Centroid, major-axis angle (rad in `[0, pi)`) and the two principal variances
/// `(major, minor)` [m^2] of a point set (population covariance). `None` for fewer than
/// two points.
pub fn principal_axis(points: &[[f64; 2]]) -> Option<([f64; 2], f64, f64, f64)> {
    if points.len() < 2 {
        return None;
    }
    let n = points.len() as f64;
    let cx = points.iter().map(|p| p[0]).sum::<f64>() / n;
    let cy = points.iter().map(|p| p[1]).sum::<f64>() / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let (dx, dy) = (p[0] - cx, p[1] - cy);
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    let (sxx, sxy, syy) = (sxx / n, sxy / n, syy / n);
    let m = 0.5 * (sxx + syy);
    let r = (0.5 * (sxx - syy)).hypot(sxy);
    let mut a = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    if a < 0.0 {
        a += PI;
    }
    if a >= PI {
        a -= PI;
    }
    Some(([cx, cy], a, m + r, (m - r).max(0.0)))
}

/// A shear band of one snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct ShearBand {
    /// Particle is in the band.
    pub mask: Vec<bool>,
    /// Threshold on the maximum shear used.
    pub threshold: f64,
    /// Particles in the band.
    pub n_band: usize,
    /// `n_band` over the particles with a finite, selected strain.
    pub fraction: f64,
    /// Inclination of the band's principal axis from +x [rad], `[0, pi)`; `None` with
    /// fewer than 3 band particles.
    pub inclination: Option<f64>,
    /// Thickness `sqrt(12) * std` of the band particles across the axis [m]: the width of
    /// a uniformly filled strip with that spread. `None` with fewer than 3 band particles.
    pub thickness: Option<f64>,
    /// Centroid of the band particles [m]; `None` with fewer than 3.
    pub centroid: Option<[f64; 2]>,
}

/// The band mask of `max_shear` and its geometry from `positions` [m].
pub fn shear_band(
    positions: &[[f64; 2]],
    max_shear: &[f64],
    include: Option<&[bool]>,
    threshold: BandThreshold,
) -> Result<ShearBand> {
    validate::same_len("max_shear", max_shear.len(), "positions", positions.len())?;
    validate::finite_points("positions", positions)?;
    let (mask, t) = band_mask(max_shear, include, threshold)?;
    let valid = (0..max_shear.len())
        .filter(|&i| max_shear[i].is_finite() && include.is_none_or(|m| m[i]))
        .count();
    let pts: Vec<[f64; 2]> = (0..positions.len())
        .filter(|&i| mask[i])
        .map(|i| positions[i])
        .collect();
    let axis = if pts.len() >= 3 {
        principal_axis(&pts)
    } else {
        None
    };
    Ok(ShearBand {
        n_band: pts.len(),
        fraction: pts.len() as f64 / valid.max(1) as f64,
        threshold: t,
        inclination: axis.map(|a| a.1),
        thickness: axis.map(|a| (12.0 * a.3).sqrt()),
        centroid: axis.map(|a| a.0),
        mask,
    })
}

/// The band along the strongest dominant orientation of a [`ModeReport`]: the
/// particles whose local orientation lies within 15 degrees of it, of the part that
/// holds most of them (the longest band segment at that angle).
#[derive(Debug, Clone, PartialEq)]
pub struct DominantBand {
    /// The orientation, from +x [rad], `[0, pi)`: rising bands (`/`) in `(0, pi/2)`,
    /// falling ones (`\`) in `(pi/2, pi)`.
    pub inclination: f64,
    /// `sqrt(12) * std` of the particles across the inclination [m].
    pub thickness: f64,
    /// Their centroid [m].
    pub centroid: [f64; 2],
    /// Their ids, ascending.
    pub particles: Vec<usize>,
}

/// Angle within which a particle's local orientation belongs to a dominant band: the
/// half width of the mode histogram's peak window (three 10-degree bins).
const ALIGNED: f64 = 15.0 * PI / 180.0;

/// The band of `report`'s strongest orientation (see [`DominantBand`]); `None` when
/// the mode found none (diffuse) or fewer than three particles are aligned with it.
pub fn dominant_band(positions: &[[f64; 2]], report: &ModeReport) -> Option<DominantBand> {
    let &o = report.orientations.first()?;
    band_along(positions, report, o)
}

/// The band of `report` along its orientation `o` (one of `report.orientations`), as
/// [`dominant_band`] finds the strongest one's.
pub fn band_along(positions: &[[f64; 2]], report: &ModeReport, o: f64) -> Option<DominantBand> {
    let aligned = |a: f64| {
        let d = (a - o).rem_euclid(PI);
        d.min(PI - d) <= ALIGNED
    };
    let mut count = vec![0usize; report.parts.len()];
    for (i, l) in report.local_orientation.iter().enumerate() {
        if let (Some(a), Some(p)) = (*l, report.part_of[i])
            && aligned(a)
        {
            count[p] += 1;
        }
    }
    // The first part with the most aligned particles.
    let (best, &most) = count
        .iter()
        .enumerate()
        .max_by(|x, y| x.1.cmp(y.1).then(y.0.cmp(&x.0)))?;
    if most < 3 {
        return None;
    }
    let particles: Vec<usize> = (0..positions.len())
        .filter(|&i| {
            report.part_of[i] == Some(best) && report.local_orientation[i].is_some_and(aligned)
        })
        .collect();
    let k = particles.len() as f64;
    let cx = particles.iter().map(|&i| positions[i][0]).sum::<f64>() / k;
    let cy = particles.iter().map(|&i| positions[i][1]).sum::<f64>() / k;
    let normal = [-o.sin(), o.cos()];
    let var = particles
        .iter()
        .map(|&i| {
            let across = (positions[i][0] - cx) * normal[0] + (positions[i][1] - cy) * normal[1];
            across * across
        })
        .sum::<f64>()
        / k;
    Some(DominantBand {
        inclination: o,
        thickness: (12.0 * var).sqrt(),
        centroid: [cx, cy],
        particles,
    })
}

/// Mobilised friction angle `phi = asin((sigma_1 - sigma_3)/(sigma_1 + sigma_3))` [rad] from
/// compression-positive principal stresses [Pa] with `sigma_1 >= sigma_3 >= 0`,
/// `sigma_1 > 0`.
pub fn mobilized_friction_angle(sigma1: f64, sigma3: f64) -> Result<f64> {
    validate::finite_scalar("sigma1", sigma1)?;
    validate::finite_scalar("sigma3", sigma3)?;
    if !(sigma1 > 0.0 && sigma3 >= 0.0 && sigma1 >= sigma3) {
        return Err(AnalysisError::InvalidParameter {
            argument: "sigma3",
            reason: format!("need sigma1 >= sigma3 >= 0 and sigma1 > 0 (got {sigma1}, {sigma3})"),
        });
    }
    Ok(((sigma1 - sigma3) / (sigma1 + sigma3)).asin())
}

/// Mohr–Coulomb band inclination `45 deg + phi/2` [rad], measured from the major principal
/// plane (the plane on which `sigma_1` acts, normal to the `sigma_1` direction).
pub fn mohr_coulomb_inclination(phi: f64) -> f64 {
    FRAC_PI_4 + 0.5 * phi
}

/// Measured band inclination against Mohr–Coulomb.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MohrCoulomb {
    /// Band angle from the major principal plane [rad], in `[0, pi/2]`.
    pub measured: f64,
    /// `45 deg + phi/2` [rad].
    pub predicted: f64,
    /// `measured - predicted` [rad].
    pub difference: f64,
}

/// Compare a band inclination (from +x, rad) with Mohr–Coulomb, given the direction of
/// `sigma_1` (from +x, rad; `pi/2` for vertical loading) and the friction angle `phi` [rad].
pub fn compare_mohr_coulomb(inclination: f64, sigma1_direction: f64, phi: f64) -> MohrCoulomb {
    let plane = sigma1_direction + FRAC_PI_2;
    let mut a = (inclination - plane).rem_euclid(PI);
    if a > FRAC_PI_2 {
        a = PI - a;
    }
    let predicted = mohr_coulomb_inclination(phi);
    MohrCoulomb {
        measured: a,
        predicted,
        difference: a - predicted,
    }
}

/// The inputs of one snapshot for [`band_evolution`].
#[derive(Debug, Clone, Copy)]
pub struct BandSnapshot<'a> {
    /// Current positions [m].
    pub positions: &'a [[f64; 2]],
    /// Radii [m].
    pub radii: &'a [f64],
    /// Maximum shear strain of each particle (e.g. from the reference state).
    pub max_shear: &'a [f64],
    /// Optional selection (e.g. the heterogeneity inclusion mask).
    pub include: Option<&'a [bool]>,
}

/// Band and mode of one snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotBands {
    /// The band.
    pub band: ShearBand,
    /// Its connected parts and the deformation mode.
    pub mode: ModeReport,
    /// The band followed from snapshot to snapshot: in the first snapshot with a band
    /// its strongest orientation ([`dominant_band`]), then in each later one the
    /// orientation closest to the band last followed (so that a band is not swapped
    /// for its conjugate when the two trade strength while both are found), or the
    /// strongest when none is within [`FOLLOW_TOLERANCE`] of it (then it may be the
    /// conjugate) or too few particles lie along it.
    pub dominant: Option<DominantBand>,
}

/// Largest change of orientation, between snapshots, of a band [`band_evolution`]
/// follows [choice]: 30 degrees, the mode classification's separation of distinct
/// orientations (conjugate bands lie 60-90 degrees apart).
pub const FOLLOW_TOLERANCE: f64 = 30.0 * PI / 180.0;

/// Band generation and growth over a sequence of snapshots: band, parts and mode of each.
pub fn band_evolution(
    snapshots: &[BandSnapshot<'_>],
    threshold: BandThreshold,
    mode_params: &ModeParams,
) -> Result<Vec<SnapshotBands>> {
    if snapshots.is_empty() {
        return Err(AnalysisError::EmptyRegion {
            argument: "snapshots",
            what: "snapshot",
        });
    }
    let mut followed: Option<f64> = None;
    snapshots
        .iter()
        .map(|s| {
            let band = shear_band(s.positions, s.max_shear, s.include, threshold)?;
            let mode = classify_deformation(s.positions, s.radii, &band.mask, mode_params)?;
            let gap = |a: f64, b: f64| {
                let d = (a - b).rem_euclid(PI);
                d.min(PI - d)
            };
            let near = followed.and_then(|f| {
                mode.orientations
                    .iter()
                    .copied()
                    .filter(|&o| gap(o, f) <= FOLLOW_TOLERANCE)
                    .min_by(|&x, &y| gap(x, f).total_cmp(&gap(y, f)))
            });
            let dominant = near
                .and_then(|o| band_along(s.positions, &mode, o))
                .or_else(|| dominant_band(s.positions, &mode));
            if let Some(d) = &dominant {
                followed = Some(d.inclination);
            }
            Ok(SnapshotBands {
                band,
                mode,
                dominant,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn threshold_validate_rejects_each_bad_number() {
        assert_eq!(BandThreshold::default().validate(), Ok(()));
        assert_eq!(BandThreshold::MeanPlusStd(2.0).validate(), Ok(()));
        assert_eq!(BandThreshold::MeanPlusStd(0.0).validate(), Ok(()));
        assert_eq!(BandThreshold::Absolute(-0.1).validate(), Ok(()));
        for bad in [
            BandThreshold::MeanPlusStd(-1.0),
            BandThreshold::MeanPlusStd(f64::NAN),
            BandThreshold::MeanPlusStd(f64::INFINITY),
        ] {
            assert!(matches!(
                bad.validate(),
                Err(AnalysisError::InvalidParameter {
                    argument: "threshold",
                    ..
                })
            ));
        }
        assert!(matches!(
            BandThreshold::Absolute(f64::NAN).validate(),
            Err(AnalysisError::InvalidParameter {
                argument: "threshold",
                ..
            })
        ));
        // `band_mask` refuses it before looking at the values.
        assert!(band_mask(&[1.0, 2.0], None, BandThreshold::MeanPlusStd(-1.0)).is_err());
    }

    #[test]
    fn mask_threshold_mean_plus_two_std() {
        // Values 0 x 99 and 10 once: mean 0.1, std sqrt(0.99) ~ 0.995, threshold ~ 2.09.
        let mut v = vec![0.0; 99];
        v.push(10.0);
        let (m, t) = band_mask(&v, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
        assert!((t - (0.1 + 2.0 * 0.99f64.sqrt())).abs() < 1e-12);
        assert_eq!(m.iter().filter(|&&b| b).count(), 1);
        assert!(m[99]);
        // NaN is excluded, not propagated.
        v[0] = f64::NAN;
        let (m, t) = band_mask(&v, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
        assert!(t.is_finite() && !m[0]);
        assert!(matches!(
            band_mask(&[f64::NAN], None, BandThreshold::MeanPlusStd(2.0)),
            Err(AnalysisError::EmptyRegion {
                argument: "max_shear",
                ..
            })
        ));
    }

    #[test]
    fn mohr_coulomb_angles() {
        // sigma1 = 3, sigma3 = 1: sin(phi) = 1/2, phi = 30 deg, predicted 60 deg.
        let phi = mobilized_friction_angle(3.0, 1.0).unwrap();
        assert!((phi - 30f64.to_radians()).abs() < 1e-14);
        // Vertical loading: a band at 60 deg from +x is 60 deg from the horizontal
        // major principal plane; one at 120 deg is too.
        for inc in [60.0f64, 120.0] {
            let c = compare_mohr_coulomb(inc.to_radians(), FRAC_PI_2, phi);
            assert!((c.measured - 60f64.to_radians()).abs() < 1e-14, "{inc}");
            assert!(c.difference.abs() < 1e-14);
        }
        assert!(mobilized_friction_angle(1.0, 3.0).is_err());
    }

    #[test]
    fn axis_of_a_strip() {
        // Points on a strip of width 1 at 30 degrees, spread uniformly across it.
        let t = 30f64.to_radians();
        let (u, v) = ([t.cos(), t.sin()], [-t.sin(), t.cos()]);
        let mut pts = Vec::new();
        for i in 0..200 {
            for j in 0..20 {
                let (s, w) = (i as f64 * 0.1 - 10.0, (j as f64 + 0.5) / 20.0 - 0.5);
                pts.push([s * u[0] + w * v[0], s * u[1] + w * v[1]]);
            }
        }
        let (_, a, _, minor) = principal_axis(&pts).unwrap();
        assert!((a - t).abs() < 1e-12);
        // 20 evenly spaced samples of a unit strip: variance (1 - 1/20^2)/12.
        assert!(((12.0 * minor).sqrt() - (1.0f64 - 1.0 / 400.0).sqrt()).abs() < 1e-12);
    }
}
