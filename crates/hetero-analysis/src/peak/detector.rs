//! The first-peak detector: parameters, the local maxima with their drops and prominences, and the first and global peaks.

use super::markers::{PeakMarkers, peak_markers};
use crate::error::{AnalysisError, Result};
use crate::validate;

/// Parameters of the first-peak search and of its markers (SPEC §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakParams {
    /// Width of the centred moving average applied to q before the search, in samples
    /// (odd and at least 1; near the ends the window shrinks symmetrically). Default 1: no
    /// smoothing — the prominence threshold alone rejects noise, and smoothing shifts and
    /// lowers peaks.
    pub smoothing_window: usize,
    /// Prominence threshold as a fraction of `max(q)`, in [0, 1). Default 0.02, a
    /// provisional [choice]: SPEC §5 sets the threshold above the spread of
    /// rounding-perturbed replicates, which only a measurement gives
    /// ([`replicate_spread`](super::replicate_spread)); pass that measured value as
    /// [`min_prominence`](Self::min_prominence).
    pub prominence_fraction: f64,
    /// Absolute prominence threshold [Pa] (finite and > 0), e.g. the maximum replicate
    /// spread of q. When given, the larger of it and `prominence_fraction * max(q)` is
    /// used. Default `None`: the fraction alone.
    pub min_prominence: Option<f64>,
    /// Fewest samples that must precede a first peak, counted from the first sample of the
    /// curve (a maximum at index `i` has `i` before it). Default 10 (SPEC §5): a maximum
    /// resolved by fewer rows is a start-up transient, not a material peak.
    pub min_rows_before: usize,
    /// Width of the centred moving average of the markers' slopes and of the sliding
    /// fraction, in samples (odd and at least 1). Default 5 [choice]: the slope
    /// `d eps_v / d eps_a` is then a secant over 6 row intervals instead of 2, damping
    /// row-to-row noise about threefold while spanning only a few rows; a centred window
    /// leaves the zero of a locally symmetric maximum of `eps_v` in place.
    pub marker_window: usize,
}

impl Default for PeakParams {
    fn default() -> Self {
        Self {
            smoothing_window: 1,
            prominence_fraction: 0.02,
            min_prominence: None,
            min_rows_before: 10,
            marker_window: 5,
        }
    }
}

/// An odd window width `>= 1`, else an error naming `argument`.
pub(super) fn check_window(argument: &'static str, w: usize) -> Result<()> {
    if w == 0 || w.is_multiple_of(2) {
        return Err(AnalysisError::InvalidParameter {
            argument,
            reason: format!("{w} must be odd and >= 1"),
        });
    }
    Ok(())
}

/// Finite, non-decreasing strain of at least 3 samples.
pub(super) fn check_strain(strain: &[f64]) -> Result<()> {
    validate::finite_values("strain", strain)?;
    if strain.len() < 3 {
        return Err(AnalysisError::InvalidParameter {
            argument: "strain",
            reason: format!("{} samples; a peak needs at least 3", strain.len()),
        });
    }
    if let Some(i) = strain.windows(2).position(|w| w[1] < w[0]) {
        return Err(AnalysisError::InvalidParameter {
            argument: "strain",
            reason: format!("decreases at sample {}", i + 1),
        });
    }
    Ok(())
}

impl PeakParams {
    /// Checks every field; the error names the field at fault.
    pub fn validate(&self) -> Result<()> {
        check_window("smoothing_window", self.smoothing_window)?;
        let f = self.prominence_fraction;
        if !(0.0..1.0).contains(&f) {
            return Err(AnalysisError::InvalidParameter {
                argument: "prominence_fraction",
                reason: format!("{f} must lie in [0, 1)"),
            });
        }
        if let Some(p) = self.min_prominence {
            validate::positive_scalar("min_prominence", p)?;
        }
        check_window("marker_window", self.marker_window)
    }

    /// The prominence threshold [Pa] for a curve whose largest q is `max_q`: the larger of
    /// `prominence_fraction * max_q` and `min_prominence`.
    pub fn threshold(&self, max_q: f64) -> f64 {
        let relative = self.prominence_fraction * max_q;
        self.min_prominence.map_or(relative, |p| p.max(relative))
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
    /// Topographic prominence [Pa]: the smaller of the rise from the lowest point on the
    /// left and the [`drop`](Self::drop) on the right, each side walked until a higher
    /// sample (or the curve's end). For the first peak on the (smoothed) search curve; for
    /// the global peak on q, where it is `max - min` of the part before the peak.
    pub prominence: f64,
    /// Softening after the peak [Pa]: its height less the lowest value q reaches after it
    /// before exceeding it again (or by the curve's end). For the first peak on the
    /// (smoothed) search curve; for the global peak on q, `max - min` after the peak.
    pub drop: f64,
}

/// The first and global peaks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    /// The first local maximum with at least `min_rows_before` samples before it and both
    /// its drop and its prominence at least the threshold; `None` when the curve has none
    /// (it only hardens, its only maxima are start-up or noise, or its only maximum is the
    /// last sample).
    pub first: Option<Peak>,
    /// Global maximum (the first sample of the largest value).
    pub global: Peak,
    /// The prominence threshold used [Pa] ([`PeakParams::threshold`]).
    pub threshold: f64,
}

/// The first and global peaks with their markers ([`peak_report`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakReport {
    /// The first peak, as [`Peaks::first`].
    pub first: Option<Peak>,
    /// The global peak, as [`Peaks::global`].
    pub global: Peak,
    /// The prominence threshold used [Pa].
    pub threshold: f64,
    /// Onset of dilatancy, maximum dilatancy rate and the jump of the sliding fraction.
    pub markers: PeakMarkers,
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

/// A local maximum: index, topographic prominence, drop on its right.
struct Maximum {
    index: usize,
    prominence: f64,
    drop: f64,
}

/// Every local maximum of `y` (plateaus count once, at their middle sample), excluding
/// the two end samples.
fn maxima(y: &[f64]) -> Vec<Maximum> {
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
                let h = y[i];
                let left_min = y[..i]
                    .iter()
                    .rev()
                    .take_while(|&&v| v <= h)
                    .fold(h, |m, &v| m.min(v));
                let right_min = y[j + 1..]
                    .iter()
                    .take_while(|&&v| v <= h)
                    .fold(h, |m, &v| m.min(v));
                out.push(Maximum {
                    index: (i + j) / 2,
                    prominence: h - left_min.max(right_min),
                    drop: h - right_min,
                });
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    out
}

/// Local maxima of `y` (plateaus count once, at their middle sample), excluding the two
/// end samples, with their topographic prominence: the height above the higher of the two
/// lowest points reached before meeting a higher sample (or the curve's end) on each side.
pub fn local_maxima(y: &[f64]) -> Vec<(usize, f64)> {
    maxima(y)
        .into_iter()
        .map(|m| (m.index, m.prominence))
        .collect()
}

/// First and global peaks of `q(eps_a)` (SPEC §5). `strain` must be finite and
/// non-decreasing; `q` [Pa] finite, same length, at least 3 samples, with `max(q) > 0`.
///
/// The first peak is the first local maximum of the search curve (q smoothed over
/// `smoothing_window`) with at least `min_rows_before` samples before it whose drop —
/// how far q falls below it before exceeding it again — is at least the threshold, and
/// whose prominence is too: the latter also asks for a rise of the threshold on its left,
/// so a maximum on the decaying tail of a start-up spike is not a first peak.
pub fn find_peaks(strain: &[f64], q: &[f64], params: &PeakParams) -> Result<Peaks> {
    validate::same_len("q", q.len(), "strain", strain.len())?;
    check_strain(strain)?;
    validate::finite_values("q", q)?;
    params.validate()?;
    let (gi, gmax) =
        q.iter().enumerate().fold(
            (0, f64::NEG_INFINITY),
            |b, (i, &v)| if v > b.1 { (i, v) } else { b },
        );
    if gmax <= 0.0 {
        return Err(AnalysisError::InvalidParameter {
            argument: "q",
            reason: format!("max(q) = {gmax} must be > 0"),
        });
    }
    let w = params.smoothing_window;
    let y = if w > 1 {
        moving_average(q, w)
    } else {
        q.to_vec()
    };
    let threshold = params.threshold(gmax);
    let first = maxima(&y)
        .into_iter()
        .find(|m| {
            m.index >= params.min_rows_before && m.drop >= threshold && m.prominence >= threshold
        })
        .map(|m| Peak {
            index: m.index,
            strain: strain[m.index],
            stress: q[m.index],
            prominence: m.prominence,
            drop: m.drop,
        });
    let min_of = |s: &[f64]| s.iter().copied().fold(f64::INFINITY, f64::min);
    let global = Peak {
        index: gi,
        strain: strain[gi],
        stress: gmax,
        prominence: gmax - min_of(&q[..=gi]),
        drop: gmax - min_of(&q[gi..]),
    };
    Ok(Peaks {
        first,
        global,
        threshold,
    })
}

/// The first and global peaks of `q(eps_a)` ([`find_peaks`]) with the markers beside
/// them ([`peak_markers`] over `params.marker_window`): `volumetric` is the volumetric
/// strain (compression positive) and `sliding` the sliding fraction of the contacts, each
/// per sample of `strain` or `None`.
pub fn peak_report(
    strain: &[f64],
    q: &[f64],
    volumetric: Option<&[f64]>,
    sliding: Option<&[f64]>,
    params: &PeakParams,
) -> Result<PeakReport> {
    let peaks = find_peaks(strain, q, params)?;
    let markers = peak_markers(strain, volumetric, sliding, params.marker_window)?;
    Ok(PeakReport {
        first: peaks.first,
        global: peaks.global,
        threshold: peaks.threshold,
        markers,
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
            // The drop from the bump's top (about 1.0) to the dip (about 0.85 here) is
            // far above the 2 % threshold, and the prominence cannot exceed the drop.
            assert!(first.drop > 0.1 && first.prominence <= first.drop);
            // The noise makes many local maxima; the threshold is what skips them.
            let maxima = local_maxima(&q);
            assert!(
                maxima.len() > 20,
                "seed {seed}: only {} maxima",
                maxima.len()
            );
            assert!(maxima.iter().filter(|m| m.1 >= p.threshold).count() < maxima.len() / 5);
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
        assert_eq!((p.global.prominence, p.global.drop), (9.0, 0.0));
        let q = [0.0, 1.0, 2.0, 2.0, 2.0, 1.0, 0.5, 3.0, 0.0];
        assert_eq!(local_maxima(&q), vec![(3, 1.5), (7, 3.0)]);
    }

    #[test]
    fn drop_is_measured_until_q_exceeds_the_peak() {
        // Maximum 2 at index 12; q falls to 1.7 (drop 0.3), then rises past 2. With a
        // threshold of 0.25 it is the first peak, with 0.35 it is not, and the next
        // maximum (4 at index 16, falling to 0 at the end) is taken instead.
        let mut q: Vec<f64> = (0..=12).map(|i| i as f64 / 6.0).collect();
        q.extend([1.7, 1.9, 3.0, 4.0, 2.0, 0.0]);
        let eps: Vec<f64> = (0..q.len()).map(|i| 0.001 * i as f64).collect();
        let with = |t: f64| PeakParams {
            prominence_fraction: 0.0,
            min_prominence: Some(t),
            ..Default::default()
        };
        let p = find_peaks(&eps, &q, &with(0.25)).unwrap();
        let f = p.first.unwrap();
        assert_eq!(f.index, 12);
        assert!((f.drop - 0.3).abs() < 1e-12 && (f.prominence - 0.3).abs() < 1e-12);
        let p = find_peaks(&eps, &q, &with(0.35)).unwrap();
        assert_eq!(p.first.unwrap().index, 16);
        assert_eq!(p.threshold, 0.35);
    }

    #[test]
    fn threshold_is_the_larger_of_fraction_and_absolute() {
        let p = PeakParams {
            prominence_fraction: 0.02,
            min_prominence: Some(5e3),
            ..Default::default()
        };
        assert_eq!(p.threshold(1e5), 5e3);
        assert_eq!(p.threshold(1e6), 0.02 * 1e6);
        assert_eq!(PeakParams::default().threshold(1e6), 0.02 * 1e6);
    }

    #[test]
    fn invalid_parameters_name_their_field() {
        let bad = |p: PeakParams| find_peaks(&[0.0, 1.0, 2.0], &[0.0, 1.0, 0.0], &p);
        let d = PeakParams::default();
        for (p, field) in [
            (
                PeakParams {
                    smoothing_window: 2,
                    ..d
                },
                "smoothing_window",
            ),
            (
                PeakParams {
                    smoothing_window: 0,
                    ..d
                },
                "smoothing_window",
            ),
            (
                PeakParams {
                    prominence_fraction: f64::NAN,
                    ..d
                },
                "prominence_fraction",
            ),
            (
                PeakParams {
                    prominence_fraction: 1.0,
                    ..d
                },
                "prominence_fraction",
            ),
            (
                PeakParams {
                    marker_window: 4,
                    ..d
                },
                "marker_window",
            ),
        ] {
            assert!(
                matches!(bad(p), Err(AnalysisError::InvalidParameter { argument, .. }) if argument == field),
                "{field}"
            );
        }
        assert!(matches!(
            bad(PeakParams {
                min_prominence: Some(-1.0),
                ..d
            }),
            Err(AnalysisError::InvalidParameter {
                argument: "min_prominence",
                ..
            })
        ));
        assert!(matches!(
            bad(PeakParams {
                min_prominence: Some(f64::INFINITY),
                ..d
            }),
            Err(AnalysisError::InvalidParameter {
                argument: "min_prominence",
                ..
            })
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
            find_peaks(&[0.0, 1.0], &[0.0, 1.0], &PeakParams::default()),
            Err(AnalysisError::InvalidParameter {
                argument: "strain",
                ..
            })
        ));
        assert!(matches!(
            find_peaks(&[0.0, 1.0, 2.0], &[0.0, -1.0, 0.0], &PeakParams::default()),
            Err(AnalysisError::InvalidParameter { argument: "q", .. })
        ));
    }
}
