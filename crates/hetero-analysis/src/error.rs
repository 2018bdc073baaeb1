//! The crate's error type: every variant names the offending argument and, where one exists, the index.

use thiserror::Error;

/// Why an analysis refused its input.
///
/// Every variant carries the name of the argument at fault (as written in the function's
/// signature, e.g. `"positions"`) so a caller — or the Python binding — can point at it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum AnalysisError {
    /// Two arrays that must describe the same objects have different lengths.
    #[error("`{argument}` has {found} entries but `{reference}` has {expected}")]
    LengthMismatch {
        /// The argument whose length is wrong.
        argument: &'static str,
        /// Its length.
        found: usize,
        /// The length it must have.
        expected: usize,
        /// The argument that fixes the expected length.
        reference: &'static str,
    },
    /// A coordinate or value is NaN or infinite.
    #[error("`{argument}[{index}]` is not finite")]
    NonFinite {
        /// The argument holding the value.
        argument: &'static str,
        /// Index of the first offending entry.
        index: usize,
    },
    /// A value that must be strictly positive (a radius, an area, a thickness) is not.
    #[error("`{argument}[{index}]` = {value} must be > 0")]
    NonPositive {
        /// The argument holding the value.
        argument: &'static str,
        /// Index of the first offending entry (0 for a scalar argument).
        index: usize,
        /// The value found.
        value: f64,
    },
    /// Two points coincide, so distances and polar angles between them are undefined.
    #[error("`{argument}[{first}]` and `{argument}[{second}]` are the same point")]
    DuplicatePoint {
        /// The argument holding the points.
        argument: &'static str,
        /// Smaller index of the coincident pair.
        first: usize,
        /// Larger index of the coincident pair.
        second: usize,
    },
    /// More neighbours were asked for than the point set can give (k must be < N).
    #[error("`{argument}` = {k} neighbours requested but there are only {n} points (need k < N)")]
    TooFewPoints {
        /// The argument that sets k.
        argument: &'static str,
        /// Neighbours requested.
        k: usize,
        /// Points available.
        n: usize,
    },
    /// An index (a contact's particle, a neighbour id) points outside its array.
    #[error("`{argument}[{index}]` refers to item {value}, but there are only {len}")]
    IndexOutOfRange {
        /// The argument holding the index.
        argument: &'static str,
        /// Position of the offending entry in that argument.
        index: usize,
        /// The index found.
        value: usize,
        /// Number of items it may refer to.
        len: usize,
    },
    /// A region, mask or sample holds nothing to average over.
    #[error("`{argument}` selects no {what}")]
    EmptyRegion {
        /// The argument that defines the region or selection.
        argument: &'static str,
        /// What was expected inside (e.g. "particle", "cell").
        what: &'static str,
    },
    /// A scalar parameter is outside its allowed range.
    #[error("`{argument}` is invalid: {reason}")]
    InvalidParameter {
        /// The parameter.
        argument: &'static str,
        /// What is allowed.
        reason: String,
    },
    /// A statistic is undefined because its input does not vary (zero variance).
    #[error("`{argument}` has zero variance over the {count} samples used")]
    ZeroVariance {
        /// The argument that does not vary.
        argument: &'static str,
        /// Number of samples used.
        count: usize,
    },
}

impl AnalysisError {
    /// The same error naming `argument` instead: for a caller whose own name for the
    /// argument differs from the crate's (the Python binding's `k_std` for the number of
    /// a [`crate::BandThreshold`], which the crate calls `threshold`).
    pub fn with_argument(self, argument: &'static str) -> Self {
        use AnalysisError::*;
        match self {
            LengthMismatch {
                found,
                expected,
                reference,
                ..
            } => LengthMismatch {
                argument,
                found,
                expected,
                reference,
            },
            NonFinite { index, .. } => NonFinite { argument, index },
            NonPositive { index, value, .. } => NonPositive {
                argument,
                index,
                value,
            },
            DuplicatePoint { first, second, .. } => DuplicatePoint {
                argument,
                first,
                second,
            },
            TooFewPoints { k, n, .. } => TooFewPoints { argument, k, n },
            IndexOutOfRange {
                index, value, len, ..
            } => IndexOutOfRange {
                argument,
                index,
                value,
                len,
            },
            EmptyRegion { what, .. } => EmptyRegion { argument, what },
            InvalidParameter { reason, .. } => InvalidParameter { argument, reason },
            ZeroVariance { count, .. } => ZeroVariance { argument, count },
        }
    }

    /// The argument the error names.
    pub fn argument(&self) -> &'static str {
        use AnalysisError::*;
        match self {
            LengthMismatch { argument, .. }
            | NonFinite { argument, .. }
            | NonPositive { argument, .. }
            | DuplicatePoint { argument, .. }
            | TooFewPoints { argument, .. }
            | IndexOutOfRange { argument, .. }
            | EmptyRegion { argument, .. }
            | InvalidParameter { argument, .. }
            | ZeroVariance { argument, .. } => argument,
        }
    }
}

/// The crate's result type.
pub type Result<T> = std::result::Result<T, AnalysisError>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn with_argument_renames_only_the_argument() {
        let e = AnalysisError::InvalidParameter {
            argument: "threshold",
            reason: "r".into(),
        };
        let r = e.with_argument("k_std");
        assert_eq!(r.argument(), "k_std");
        assert_eq!(r.to_string(), "`k_std` is invalid: r");
        let e = AnalysisError::NonFinite {
            argument: "threshold",
            index: 0,
        };
        assert_eq!(
            e.with_argument("k_std").to_string(),
            "`k_std[0]` is not finite"
        );
    }
}
