//! The first peak of q(eps_a) with its physical markers and replicate statistics, and the least-squares line of peak against heterogeneity (SPEC §5).
//!
//! The first peak is a material event, not a start-up transient: the first local maximum
//! of the quasi-static `q(eps_a)` that has at least [`PeakParams::min_rows_before`]
//! samples before it and is followed by a sustained softening — q falls at least the
//! prominence threshold below it before exceeding it again — and that stands at least
//! the threshold above the lowest point on its left (its topographic prominence, so a
//! maximum on the decaying tail of a start-up spike is not taken). The threshold is to
//! be set above the spread of rounding-perturbed replicates, measured with
//! [`replicate_spread`] and passed as [`PeakParams::min_prominence`]; the replicates'
//! first peaks give its uncertainty through [`replicate_peak_stats`]. [`peak_report`]
//! returns the first and global peaks with the markers beside them: onset of dilatancy,
//! maximum dilatancy rate and the jump of the sliding fraction ([`peak_markers`]).

mod detector;
mod markers;
mod regression;
mod replicates;

pub use detector::{
    Peak, PeakParams, PeakReport, Peaks, find_peaks, local_maxima, moving_average, peak_report,
};
pub use markers::{Marker, PeakMarkers, peak_markers};
pub use regression::{LinearFit, linear_fit};
pub use replicates::{ReplicatePeakStats, ReplicateSpread, replicate_peak_stats, replicate_spread};
