//! Replicates that differ only by rounding: the spread of their q curves, which sets the first-peak threshold, and the statistics of their first peaks, which give its uncertainty (SPEC §5).

use crate::error::{AnalysisError, Result};
use crate::validate;

/// Mean and sample standard deviation of the replicates' first peaks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReplicatePeakStats {
    /// Number of replicates (first peaks) averaged.
    pub n: usize,
    /// Mean strain of the first peak.
    pub mean_strain: f64,
    /// Sample standard deviation (n - 1 in the denominator) of the strain; NaN for n < 2.
    pub std_strain: f64,
    /// Mean stress of the first peak [Pa].
    pub mean_stress: f64,
    /// Sample standard deviation of the stress [Pa]; NaN for n < 2.
    pub std_stress: f64,
}

fn mean_std(x: impl Iterator<Item = f64> + Clone, n: usize) -> (f64, f64) {
    let nf = n as f64;
    let mean = x.clone().sum::<f64>() / nf;
    let std = if n < 2 {
        f64::NAN
    } else {
        (x.map(|v| (v - mean).powi(2)).sum::<f64>() / (nf - 1.0)).sqrt()
    };
    (mean, std)
}

/// Mean, sample standard deviation and count of the first peaks `peaks`, each
/// `[strain, stress]` (one per replicate that has a first peak; finite). The standard
/// error of the mean is `std / sqrt(n)`. Errors: no peak, a non-finite value.
pub fn replicate_peak_stats(peaks: &[[f64; 2]]) -> Result<ReplicatePeakStats> {
    validate::finite_points("peaks", peaks)?;
    let n = peaks.len();
    if n == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "peaks",
            what: "peak",
        });
    }
    let (mean_strain, std_strain) = mean_std(peaks.iter().map(|p| p[0]), n);
    let (mean_stress, std_stress) = mean_std(peaks.iter().map(|p| p[1]), n);
    Ok(ReplicatePeakStats {
        n,
        mean_strain,
        std_strain,
        mean_stress,
        std_stress,
    })
}

/// How far replicate curves `q(eps)` lie apart at the same strain.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplicateSpread {
    /// The common grid: every replicate's strain inside the range all of them cover
    /// (sorted, without repeats).
    pub strain: Vec<f64>,
    /// At each grid strain, the largest less the smallest replicate q, each replicate
    /// interpolated linearly between its samples [Pa].
    pub spread: Vec<f64>,
    /// Largest spread over the grid [Pa]: the lowest threshold that no difference between
    /// replicates reaches, what [`PeakParams::min_prominence`](super::PeakParams::min_prominence)
    /// must at least be.
    pub max: f64,
    /// Median spread over the grid [Pa] (the mean of the middle two for an even count).
    pub median: f64,
    /// Strain of the largest spread (its first grid point).
    pub strain_at_max: f64,
    /// Number of replicates.
    pub n_replicates: usize,
}

/// `y` at `x` by linear interpolation of the strictly increasing `e`, with
/// `e[0] <= x <= e[last]`.
fn interpolate(e: &[f64], y: &[f64], x: f64) -> f64 {
    let j = e.partition_point(|&s| s < x);
    if e[j] == x {
        return y[j];
    }
    let t = (x - e[j - 1]) / (e[j] - e[j - 1]);
    y[j - 1] + t * (y[j] - y[j - 1])
}

/// The spread of replicate curves `curves`, each `(strain, q)` with strictly increasing,
/// finite strain of at least 2 samples and finite q of the same length; the grids may
/// differ. The curves are compared on the common strain range (the largest first strain
/// to the smallest last strain), at every replicate's sample there, each interpolated
/// linearly. Pass the curves as the detector sees them (smoothed when
/// `smoothing_window > 1`). Errors (argument `curves`): fewer than 2 curves, a bad curve
/// (the reason names the replicate and sample), strain ranges that do not overlap.
pub fn replicate_spread(curves: &[(&[f64], &[f64])]) -> Result<ReplicateSpread> {
    let bad = |reason: String| AnalysisError::InvalidParameter {
        argument: "curves",
        reason,
    };
    if curves.len() < 2 {
        return Err(bad(format!(
            "{} curves; a spread needs at least 2",
            curves.len()
        )));
    }
    for (r, (e, q)) in curves.iter().enumerate() {
        if e.len() != q.len() {
            return Err(bad(format!(
                "replicate {r}: {} strains but {} values of q",
                e.len(),
                q.len()
            )));
        }
        if e.len() < 2 {
            return Err(bad(format!(
                "replicate {r}: {} samples; at least 2 needed",
                e.len()
            )));
        }
        if let Some(i) = e.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("replicate {r}: strain[{i}] is not finite")));
        }
        if let Some(i) = q.iter().position(|v| !v.is_finite()) {
            return Err(bad(format!("replicate {r}: q[{i}] is not finite")));
        }
        if let Some(i) = e.windows(2).position(|w| w[1] <= w[0]) {
            return Err(bad(format!(
                "replicate {r}: strain does not increase at sample {}",
                i + 1
            )));
        }
    }
    let lo = curves
        .iter()
        .map(|(e, _)| e[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let hi = curves
        .iter()
        .map(|(e, _)| e[e.len() - 1])
        .fold(f64::INFINITY, f64::min);
    if lo > hi {
        return Err(bad(format!(
            "the strain ranges do not overlap (largest start {lo}, smallest end {hi})"
        )));
    }
    let mut strain: Vec<f64> = curves
        .iter()
        .flat_map(|(e, _)| e.iter().copied())
        .filter(|&x| (lo..=hi).contains(&x))
        .collect();
    strain.sort_by(f64::total_cmp);
    strain.dedup();
    let spread: Vec<f64> = strain
        .iter()
        .map(|&x| {
            let (mn, mx) = curves
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |b, (e, q)| {
                    let v = interpolate(e, q, x);
                    (b.0.min(v), b.1.max(v))
                });
            mx - mn
        })
        .collect();
    let (k, max) =
        spread.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &v)| if v > b.1 { (i, v) } else { b },
        );
    let mut sorted = spread.clone();
    sorted.sort_by(f64::total_cmp);
    let m = sorted.len();
    let median = if m % 2 == 1 {
        sorted[m / 2]
    } else {
        0.5 * (sorted[m / 2 - 1] + sorted[m / 2])
    };
    Ok(ReplicateSpread {
        strain_at_max: strain[k],
        strain,
        spread,
        max,
        median,
        n_replicates: curves.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_hits_samples_and_midpoints() {
        let e = [0.0, 1.0, 3.0];
        let y = [0.0, 2.0, 6.0];
        assert_eq!(interpolate(&e, &y, 0.0), 0.0);
        assert_eq!(interpolate(&e, &y, 3.0), 6.0);
        assert_eq!(interpolate(&e, &y, 2.0), 4.0);
        assert_eq!(interpolate(&e, &y, 0.5), 1.0);
    }

    #[test]
    fn bad_curves_are_named() {
        let e = [0.0, 1.0, 2.0];
        let q = [1.0, 2.0, 3.0];
        let one: [(&[f64], &[f64]); 1] = [(&e, &q)];
        assert!(matches!(
            replicate_spread(&one),
            Err(AnalysisError::InvalidParameter {
                argument: "curves",
                ..
            })
        ));
        let flat = [0.0, 1.0, 1.0];
        let err = replicate_spread(&[(&e, &q), (&flat, &q)]).unwrap_err();
        assert!(err.to_string().contains("replicate 1"), "{err}");
        let far = [5.0, 6.0, 7.0];
        let err = replicate_spread(&[(&e, &q), (&far, &q)]).unwrap_err();
        assert!(err.to_string().contains("do not overlap"), "{err}");
        assert!(matches!(
            replicate_peak_stats(&[]),
            Err(AnalysisError::EmptyRegion {
                argument: "peaks",
                ..
            })
        ));
        assert!(matches!(
            replicate_peak_stats(&[[0.0, f64::NAN]]),
            Err(AnalysisError::NonFinite {
                argument: "peaks",
                index: 0
            })
        ));
    }
}
