//! First and global peak of the stress–strain curve q(eps_a), and the least-squares line of peak against heterogeneity (SPEC §5).

use crate::error::{AnalysisError, Result};
use crate::validate;

/// Parameters of the peak search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakParams {
    /// Width of the centred moving average applied before the search, in samples (odd and
    /// at least 1; near the ends the window shrinks symmetrically). Default 1: no smoothing — the
    /// prominence threshold alone rejects noise, and smoothing shifts and lowers peaks.
    pub smoothing_window: usize,
    /// Minimum prominence of the first peak as a fraction of `max(q)`, in [0, 1).
    /// Default 0.02 (SPEC §5 [choice]): above the stick–slip fluctuation of a
    /// quasi-static DEM curve, well below a real softening drop.
    pub prominence_fraction: f64,
}

impl Default for PeakParams {
    fn default() -> Self {
        Self {
            smoothing_window: 1,
            prominence_fraction: 0.02,
        }
    }
}

/// A peak of the curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peak {
    /// Sample index.
    pub index: usize,
    /// Axial strain there.
    pub strain: f64,
    /// Deviator `q` there [Pa], from the unsmoothed data.
    pub stress: f64,
    /// Prominence on the (smoothed) curve [Pa]; for the global peak, `max - min` of the
    /// curve's part after its lowest point before the peak (its full prominence).
    pub prominence: f64,
}

/// The first and global peaks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    /// First local maximum with prominence >= the threshold; `None` when the curve has none
    /// (it only hardens, or its only maximum is the last sample).
    pub first: Option<Peak>,
    /// Global maximum (the first sample of the largest value).
    pub global: Peak,
    /// The prominence threshold used [Pa].
    pub min_prominence: f64,
}

/// Centred moving average of odd width `w`, the window shrinking symmetrically at the ends.
pub fn moving_average(values: &[f64], w: usize) -> Vec<f64> {
    let h = w / 2;
    let n = values.len();
    (0..n)
        .map(|i| {
            let r = h.min(i).min(n - 1 - i);
            values[i - r..=i + r].iter().sum::<f64>() / (2 * r + 1) as f64
        })
        .collect()
}

/// Local maxima of `y` (plateaus count once, at their middle sample), excluding the two
/// end samples, with their topographic prominence: the height above the higher of the two
/// lowest points reached before meeting a higher sample (or the curve's end) on each side.
pub fn local_maxima(y: &[f64]) -> Vec<(usize, f64)> {
    let n = y.len();
    let mut out = Vec::new();
    let mut i = 1;
    while i + 1 < n {
        if y[i] > y[i - 1] {
            let mut j = i;
            while j + 1 < n && y[j + 1] == y[i] {
                j += 1;
            }
            if j + 1 < n && y[j + 1] < y[i] {
                let peak = (i + j) / 2;
                let h = y[i];
                let mut left_min = h;
                for k in (0..i).rev() {
                    if y[k] > h {
                        break;
                    }
                    left_min = left_min.min(y[k]);
                }
                let mut right_min = h;
                for &v in &y[j + 1..] {
                    if v > h {
                        break;
                    }
                    right_min = right_min.min(v);
                }
                out.push((peak, h - left_min.max(right_min)));
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}

/// First and global peaks of `q(eps_a)`. `strain` must be finite and non-decreasing;
/// `q` [Pa] finite, same length, at least 3 samples, with `max(q) > 0`.
pub fn find_peaks(strain: &[f64], q: &[f64], params: &PeakParams) -> Result<Peaks> {
    validate::same_len("q", q.len(), "strain", strain.len())?;
    validate::finite_values("strain", strain)?;
    validate::finite_values("q", q)?;
    if q.len() < 3 {
        return Err(AnalysisError::InvalidParameter {
            argument: "q",
            reason: format!("{} samples; a peak needs at least 3", q.len()),
        });
    }
    if let Some(i) = strain.windows(2).position(|w| w[1] < w[0]) {
        return Err(AnalysisError::InvalidParameter {
            argument: "strain",
            reason: format!("decreases at sample {}", i + 1),
        });
    }
    let w = params.smoothing_window;
    if w == 0 || w.is_multiple_of(2) {
        return Err(AnalysisError::InvalidParameter {
            argument: "smoothing_window",
            reason: format!("{w} must be odd and >= 1"),
        });
    }
    let f = params.prominence_fraction;
    if !(0.0..1.0).contains(&f) {
        return Err(AnalysisError::InvalidParameter {
            argument: "prominence_fraction",
            reason: format!("{f} must lie in [0, 1)"),
        });
    }
    let (gi, gmax) =
        q.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &v)| if v > b.1 { (i, v) } else { b },
        );
    if gmax.is_nan() || gmax <= 0.0 {
        return Err(AnalysisError::InvalidParameter {
            argument: "q",
            reason: format!("max(q) = {gmax} must be > 0"),
        });
    }
    let y = if w > 1 {
        moving_average(q, w)
    } else {
        q.to_vec()
    };
    let min_prominence = f * gmax;
    let first = local_maxima(&y)
        .into_iter()
        .find(|&(_, prom)| prom >= min_prominence)
        .map(|(index, prominence)| Peak {
            index,
            strain: strain[index],
            stress: q[index],
            prominence,
        });
    let before_min = q[..=gi].iter().copied().fold(f64::INFINITY, f64::min);
    let global = Peak {
        index: gi,
        strain: strain[gi],
        stress: gmax,
        prominence: gmax - before_min,
    };
    Ok(Peaks {
        first,
        global,
        min_prominence,
    })
}

/// An ordinary least-squares line `y = a + b x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinearFit {
    /// Intercept `a`.
    pub intercept: f64,
    /// Slope `b`.
    pub slope: f64,
    /// Coefficient of determination `R^2 = 1 - SS_res/SS_tot` (1 when `y` is constant and fit exactly).
    pub r_squared: f64,
    /// Standard error of `a` (residual variance with n - 2 degrees of freedom).
    pub intercept_se: f64,
    /// Standard error of `b`.
    pub slope_se: f64,
    /// Number of points.
    pub n: usize,
}

/// Least-squares line through `(x, y)` — across specimens, `x = mean(h)` (dimensionless) and
/// `y = q_peak1` [Pa]. Needs at least 3 points (for standard errors) and a non-constant `x`.
pub fn linear_fit(x: &[f64], y: &[f64]) -> Result<LinearFit> {
    validate::same_len("y", y.len(), "x", x.len())?;
    validate::finite_values("x", x)?;
    validate::finite_values("y", y)?;
    let n = x.len();
    if n < 3 {
        return Err(AnalysisError::InvalidParameter {
            argument: "x",
            reason: format!("{n} points; a line with standard errors needs at least 3"),
        });
    }
    let nf = n as f64;
    let mx = x.iter().sum::<f64>() / nf;
    let my = y.iter().sum::<f64>() / nf;
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let syy: f64 = y.iter().map(|v| (v - my).powi(2)).sum();
    if sxx == 0.0 {
        return Err(AnalysisError::ZeroVariance {
            argument: "x",
            count: n,
        });
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let ss_res: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - intercept - slope * a).powi(2))
        .sum();
    let r_squared = if syy > 0.0 { 1.0 - ss_res / syy } else { 1.0 };
    let s2 = ss_res / (nf - 2.0);
    let slope_se = (s2 / sxx).sqrt();
    let intercept_se = (s2 * (1.0 / nf + mx * mx / sxx)).sqrt();
    Ok(LinearFit {
        intercept,
        slope,
        r_squared,
        intercept_se,
        slope_se,
        n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A softening bump of height 1 at eps = 0.02, a dip to 0.8, then hardening to a
    /// global maximum of 1.3 at eps = 0.12; noise uniform in +-0.005 (0.4 % of max q).
    fn curve(noise: f64, seed: u64) -> (Vec<f64>, Vec<f64>) {
        let mut rng = SplitMix64::new(seed);
        let eps: Vec<f64> = (0..=300).map(|i| i as f64 * 0.15 / 300.0).collect();
        let q = eps
            .iter()
            .map(|&e| {
                let bump = (-((e - 0.02) / 0.008).powi(2)).exp();
                let rise = 0.8 * (1.0 - (-e / 0.004).exp());
                let hard = 0.5 * (-((e - 0.12) / 0.03).powi(2)).exp();
                rise + 0.2 * bump + hard + noise * (2.0 * rng.next_f64() - 1.0)
            })
            .collect();
        (eps, q)
    }

    #[test]
    fn first_not_global_peak_under_noise() {
        for seed in 0..10 {
            let (eps, q) = curve(0.005, seed);
            let p = find_peaks(&eps, &q, &PeakParams::default()).unwrap();
            let first = p.first.expect("first peak");
            // The bump sits at 0.02; noise of +-0.005 on a peak of curvature
            // 0.2*2/0.008^2 moves the sampled maximum by well under 0.005 in strain.
            assert!(
                (first.strain - 0.02).abs() < 0.005,
                "seed {seed}: first at {}",
                first.strain
            );
            assert!(
                (p.global.strain - 0.12).abs() < 0.01,
                "seed {seed}: global at {}",
                p.global.strain
            );
            // The noise makes many local maxima; the threshold is what skips them.
            let maxima = local_maxima(&q);
            assert!(
                maxima.len() > 20,
                "seed {seed}: only {} maxima",
                maxima.len()
            );
            assert!(maxima.iter().filter(|m| m.1 >= p.min_prominence).count() < maxima.len() / 5);
            // Smoothing keeps the same first peak.
            let sm = find_peaks(
                &eps,
                &q,
                &PeakParams {
                    smoothing_window: 5,
                    ..Default::default()
                },
            )
            .unwrap();
            assert!((sm.first.unwrap().strain - 0.02).abs() < 0.005);
        }
    }

    #[test]
    fn monotone_curve_has_no_first_peak_and_plateau_is_centred() {
        let eps: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let q: Vec<f64> = eps.iter().map(|e| 1.0 + e).collect();
        let p = find_peaks(&eps, &q, &PeakParams::default()).unwrap();
        assert!(p.first.is_none());
        assert_eq!(p.global.index, 9);
        let q = [0.0, 1.0, 2.0, 2.0, 2.0, 1.0, 0.5, 3.0, 0.0];
        assert_eq!(local_maxima(&q), vec![(3, 1.5), (7, 3.0)]);
    }

    #[test]
    fn regression_recovers_known_line() {
        // y = 2 + 3x exactly: slope, intercept exact to rounding, R^2 = 1, SE = 0.
        let x = [0.1, 0.2, 0.35, 0.5, 0.8];
        let y: Vec<f64> = x.iter().map(|v| 2.0 + 3.0 * v).collect();
        let f = linear_fit(&x, &y).unwrap();
        assert!((f.slope - 3.0).abs() < 1e-13 && (f.intercept - 2.0).abs() < 1e-13);
        assert!((f.r_squared - 1.0).abs() < 1e-13 && f.slope_se < 1e-12);
        // With noise of sd 0.05 over 200 points spread on [0, 1], the slope's standard error
        // is about 0.05/sqrt(200/12) = 0.012; the estimate lies within 4 SE and the
        // reported SE within 20 % of that.
        let mut rng = SplitMix64::new(3);
        let x: Vec<f64> = (0..200).map(|_| rng.next_f64()).collect();
        let y: Vec<f64> = x
            .iter()
            .map(|v| -1.0 + 0.5 * v + 0.05 * rng.normal())
            .collect();
        let f = linear_fit(&x, &y).unwrap();
        assert!(
            (f.slope - 0.5).abs() < 4.0 * f.slope_se,
            "slope {} se {}",
            f.slope,
            f.slope_se
        );
        assert!(
            (f.slope_se / 0.01225 - 1.0).abs() < 0.2,
            "se {}",
            f.slope_se
        );
        assert!((f.intercept + 1.0).abs() < 4.0 * f.intercept_se);
        assert!(matches!(
            linear_fit(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0]),
            Err(AnalysisError::ZeroVariance { argument: "x", .. })
        ));
        assert!(matches!(
            linear_fit(&[1.0, 2.0], &[1.0, 2.0]),
            Err(AnalysisError::InvalidParameter { argument: "x", .. })
        ));
    }

    #[test]
    fn peak_bad_input() {
        assert!(matches!(
            find_peaks(&[0.0, 1.0, 2.0], &[0.0, 1.0], &PeakParams::default()),
            Err(AnalysisError::LengthMismatch { argument: "q", .. })
        ));
        assert!(matches!(
            find_peaks(
                &[0.0, 1.0, 2.0],
                &[0.0, f64::NAN, 1.0],
                &PeakParams::default()
            ),
            Err(AnalysisError::NonFinite {
                argument: "q",
                index: 1
            })
        ));
        assert!(matches!(
            find_peaks(&[0.0, 2.0, 1.0], &[0.0, 1.0, 0.0], &PeakParams::default()),
            Err(AnalysisError::InvalidParameter {
                argument: "strain",
                ..
            })
        ));
        assert!(matches!(
            find_peaks(
                &[0.0, 1.0, 2.0],
                &[0.0, 1.0, 0.0],
                &PeakParams {
                    smoothing_window: 2,
                    ..Default::default()
                }
            ),
            Err(AnalysisError::InvalidParameter {
                argument: "smoothing_window",
                ..
            })
        ));
    }
}
