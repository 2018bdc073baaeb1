//! Input checks shared by every analysis; each returns the typed error naming the argument.

use crate::error::{AnalysisError, Result};

/// `found == expected`, else a [`AnalysisError::LengthMismatch`].
pub(crate) fn same_len(
    argument: &'static str,
    found: usize,
    reference: &'static str,
    expected: usize,
) -> Result<()> {
    if found == expected {
        Ok(())
    } else {
        Err(AnalysisError::LengthMismatch {
            argument,
            found,
            expected,
            reference,
        })
    }
}

/// Every coordinate finite.
pub(crate) fn finite_points(argument: &'static str, points: &[[f64; 2]]) -> Result<()> {
    match points
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        None => Ok(()),
        Some(index) => Err(AnalysisError::NonFinite { argument, index }),
    }
}

/// Every value finite.
pub(crate) fn finite_values(argument: &'static str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(index) => Err(AnalysisError::NonFinite { argument, index }),
    }
}

/// Every value finite and strictly positive.
pub(crate) fn positive_values(argument: &'static str, values: &[f64]) -> Result<()> {
    finite_values(argument, values)?;
    match values.iter().position(|&v| v <= 0.0) {
        None => Ok(()),
        Some(index) => Err(AnalysisError::NonPositive {
            argument,
            index,
            value: values[index],
        }),
    }
}

/// A finite, strictly positive scalar. A scalar's error is an invalid parameter
/// named without an index (the arrays' errors carry the index of the entry).
pub(crate) fn positive_scalar(argument: &'static str, value: f64) -> Result<()> {
    finite_scalar(argument, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(AnalysisError::InvalidParameter {
            argument,
            reason: format!("{value} must be > 0"),
        })
    }
}

/// A finite scalar.
pub(crate) fn finite_scalar(argument: &'static str, value: f64) -> Result<()> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(AnalysisError::InvalidParameter {
            argument,
            reason: format!("{value} is not finite"),
        })
    }
}

/// Every index `< len`.
pub(crate) fn indices_below(argument: &'static str, indices: &[usize], len: usize) -> Result<()> {
    match indices.iter().position(|&i| i >= len) {
        None => Ok(()),
        Some(index) => Err(AnalysisError::IndexOutOfRange {
            argument,
            index,
            value: indices[index],
            len,
        }),
    }
}

/// No two points coincide (exact equality of both coordinates). O(N log N), deterministic:
/// reports the coincident pair with the smallest first index among the sorted runs.
pub(crate) fn distinct_points(argument: &'static str, points: &[[f64; 2]]) -> Result<()> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_unstable_by(|&a, &b| {
        points[a][0]
            .total_cmp(&points[b][0])
            .then(points[a][1].total_cmp(&points[b][1]))
            .then(a.cmp(&b))
    });
    let mut worst: Option<(usize, usize)> = None;
    for w in order.windows(2) {
        let (a, b) = (w[0], w[1]);
        // `==` rather than bitwise: +0.0 and -0.0 are the same point.
        if points[a][0] == points[b][0] && points[a][1] == points[b][1] {
            let pair = (a.min(b), a.max(b));
            if worst.is_none_or(|w| pair < w) {
                worst = Some(pair);
            }
        }
    }
    match worst {
        None => Ok(()),
        Some((first, second)) => Err(AnalysisError::DuplicatePoint {
            argument,
            first,
            second,
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A scalar's error names it without an index, an array's names the entry.
    #[test]
    fn scalars_are_named_without_an_index() {
        let e = positive_scalar("thickness", 0.0).unwrap_err();
        assert_eq!(e.to_string(), "`thickness` is invalid: 0 must be > 0");
        let e = positive_scalar("thickness", f64::NAN).unwrap_err();
        assert_eq!(e.to_string(), "`thickness` is invalid: NaN is not finite");
        let e = finite_scalar("threshold", f64::INFINITY).unwrap_err();
        assert_eq!(e.to_string(), "`threshold` is invalid: inf is not finite");
        assert_eq!(positive_scalar("thickness", 1e-3), Ok(()));
        assert_eq!(finite_scalar("threshold", -2.0), Ok(()));
        let e = positive_values("radii", &[0.1, -0.2]).unwrap_err();
        assert_eq!(e.to_string(), "`radii[1]` = -0.2 must be > 0");
    }
}
