//! Ordinary least-squares line with R² and standard errors: the first peak against mean heterogeneity across specimens (SPEC §5).

use crate::error::{AnalysisError, Result};
use crate::validate;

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
}
