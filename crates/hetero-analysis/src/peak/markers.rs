//! Physical markers beside the first peak: onset of dilatancy, maximum dilatancy rate, jump of the sliding fraction (SPEC §5).

use super::detector::{check_strain, check_window, moving_average};
use crate::error::Result;
use crate::validate;

/// A point of a curve that marks an event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Sample index nearest the event (for the sliding jump, the later sample of the pair
    /// whose increase is reported).
    pub index: usize,
    /// Axial strain of the event (see each marker of [`PeakMarkers`] for how it is placed
    /// between samples).
    pub strain: f64,
    /// The marker's value; its meaning is given with each marker of [`PeakMarkers`].
    pub value: f64,
}

/// Onset of dilatancy, maximum dilatancy rate and the jump of the sliding fraction; each
/// `None` when its series was not given or the curve has no such event.
///
/// The slope `d eps_v / d eps_a` is the ratio of the moving averages (over
/// `marker_window` samples) of the central differences of `eps_v` and `eps_a`: a secant
/// over the window, exact for any spacing of the samples. Samples where the averaged
/// strain difference is zero have no slope and are skipped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PeakMarkers {
    /// Onset of dilatancy, `d eps_v / d eps_a = 0` with `eps_v` compression positive: the
    /// first maximum of `eps_v` after which it decreases — the first sample where the
    /// slope turns from > 0 to <= 0 and its next nonzero value is negative. `strain` is the
    /// slope's zero, interpolated linearly between the two samples; `index` the nearer of
    /// them; `value` the volumetric strain there. `None` when the slope is never positive
    /// before turning (the specimen dilates from its first sample) or never turns.
    pub dilatancy_onset: Option<Marker>,
    /// Maximum dilatancy rate: the sample of the most negative slope `d eps_v / d eps_a`
    /// (the first of equal ones); `value` is that slope. `None` when the slope is never
    /// negative.
    pub max_dilatancy_rate: Option<Marker>,
    /// Jump of the sliding fraction: the largest increase between consecutive samples of
    /// the sliding fraction smoothed over `marker_window`; `value` is that increase (a step
    /// of height H between two rows shows as `marker_window` equal increases of
    /// H / `marker_window`, and the marker sits at their centre). `strain` is the middle of
    /// the run of equal largest increases (for one pair, the mid-strain of its two
    /// samples). `None` when the smoothed fraction never increases by more than its
    /// rounding (64 ulps of its largest value).
    pub sliding_jump: Option<Marker>,
}

/// Forward difference at the first sample, central inside, backward at the last.
fn differences(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n)
        .map(|k| x[(k + 1).min(n - 1)] - x[k.saturating_sub(1)])
        .collect()
}

/// The slope `d v / d e` smoothed over `w` samples (NaN where the strain does not advance).
fn smoothed_slope(e: &[f64], v: &[f64], w: usize) -> Vec<f64> {
    let dv = moving_average(&differences(v), w);
    let de = moving_average(&differences(e), w);
    dv.iter()
        .zip(&de)
        .map(|(&a, &b)| if b > 0.0 { a / b } else { f64::NAN })
        .collect()
}

fn dilatancy_onset(e: &[f64], v: &[f64], rate: &[f64]) -> Option<Marker> {
    let n = rate.len();
    // next_sign[k]: the first finite nonzero slope at or after k.
    let mut next_sign = vec![0.0; n + 1];
    for k in (0..n).rev() {
        let r = rate[k];
        next_sign[k] = if r.is_finite() && r != 0.0 {
            r
        } else {
            next_sign[k + 1]
        };
    }
    let mut prev: Option<usize> = None;
    for k in 0..n {
        let r = rate[k];
        if !r.is_finite() {
            continue;
        }
        if let Some(p) = prev
            && rate[p] > 0.0
            && r <= 0.0
            && next_sign[k] < 0.0
        {
            let t = rate[p] / (rate[p] - r);
            let index = if t <= 0.5 { p } else { k };
            return Some(Marker {
                index,
                strain: e[p] + t * (e[k] - e[p]),
                value: v[index],
            });
        }
        prev = Some(k);
    }
    None
}

fn max_dilatancy_rate(e: &[f64], rate: &[f64]) -> Option<Marker> {
    let mut best: Option<usize> = None;
    for (k, &r) in rate.iter().enumerate() {
        if r < 0.0 && best.is_none_or(|b| r < rate[b]) {
            best = Some(k);
        }
    }
    best.map(|k| Marker {
        index: k,
        strain: e[k],
        value: rate[k],
    })
}

fn sliding_jump(e: &[f64], s: &[f64], w: usize) -> Option<Marker> {
    let sm = moving_average(s, w);
    let inc: Vec<f64> = sm.windows(2).map(|p| p[1] - p[0]).collect();
    let m = inc.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Averaging a constant fraction can leave increases of a few ulps: they are not rises.
    let scale = sm.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    if m.is_nan() || m <= 64.0 * f64::EPSILON * scale {
        return None;
    }
    // Increases equal to the largest within the rounding of the window sums form one run.
    let tie = m * (1.0 - 1e-9);
    let a = inc.iter().position(|&d| d >= tie)?;
    let b = a + inc[a..].iter().take_while(|&&d| d >= tie).count() - 1;
    // inc[k] is the increase from sample k to k + 1.
    Some(Marker {
        index: (a + b) / 2 + 1,
        strain: 0.5 * (e[a] + e[b + 1]),
        value: m,
    })
}

/// The markers beside the first peak (SPEC §5) from the volumetric strain `volumetric`
/// (compression positive) and the sliding fraction `sliding`, each per sample of
/// `strain` (finite, non-decreasing, at least 3 samples) or `None`; slopes and the
/// sliding fraction are smoothed over `marker_window` samples (odd, >= 1; see
/// [`PeakParams::marker_window`](super::PeakParams::marker_window)).
pub fn peak_markers(
    strain: &[f64],
    volumetric: Option<&[f64]>,
    sliding: Option<&[f64]>,
    marker_window: usize,
) -> Result<PeakMarkers> {
    check_strain(strain)?;
    check_window("marker_window", marker_window)?;
    let mut markers = PeakMarkers {
        dilatancy_onset: None,
        max_dilatancy_rate: None,
        sliding_jump: None,
    };
    if let Some(v) = volumetric {
        validate::same_len("volumetric", v.len(), "strain", strain.len())?;
        validate::finite_values("volumetric", v)?;
        let rate = smoothed_slope(strain, v, marker_window);
        markers.dilatancy_onset = dilatancy_onset(strain, v, &rate);
        markers.max_dilatancy_rate = max_dilatancy_rate(strain, &rate);
    }
    if let Some(s) = sliding {
        validate::same_len("sliding", s.len(), "strain", strain.len())?;
        validate::finite_values("sliding", s)?;
        markers.sliding_jump = sliding_jump(strain, s, marker_window);
    }
    Ok(markers)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::AnalysisError;

    #[test]
    fn slope_is_exact_for_a_line_on_an_uneven_grid() {
        // v = 3 e - 1 on unevenly spaced samples: every secant is 3.
        let e = [0.0, 0.1, 0.15, 0.4, 0.41, 0.7, 1.0];
        let v: Vec<f64> = e.iter().map(|x| 3.0 * x - 1.0).collect();
        for w in [1, 3, 5] {
            for r in smoothed_slope(&e, &v, w) {
                assert!((r - 3.0).abs() < 1e-12, "w {w}: {r}");
            }
        }
        // Strain that stands still over a whole window has no slope.
        let r = smoothed_slope(&[0.0, 0.0, 0.0, 1.0], &[0.0, 1.0, 2.0, 3.0], 1);
        assert!(r[1].is_nan() && r[0].is_nan() && r[2].is_finite());
    }

    #[test]
    fn a_step_of_the_sliding_fraction_is_found_at_its_centre() {
        // 0.1 up to sample 20, 0.4 from sample 21: with window 5 the smoothed fraction
        // rises by 0.3/5 over five pairs centred on the step between 20 and 21.
        let e: Vec<f64> = (0..41).map(|i| 0.001 * i as f64).collect();
        let s: Vec<f64> = (0..41).map(|i| if i <= 20 { 0.1 } else { 0.4 }).collect();
        let m = peak_markers(&e, None, Some(&s), 5)
            .unwrap()
            .sliding_jump
            .unwrap();
        assert!((m.strain - 0.0205).abs() < 1e-12, "{}", m.strain);
        assert!((m.value - 0.06).abs() < 1e-12 && m.index == 21);
        let m = peak_markers(&e, None, Some(&s), 1)
            .unwrap()
            .sliding_jump
            .unwrap();
        assert!((m.strain - 0.0205).abs() < 1e-12 && (m.value - 0.3).abs() < 1e-12);
        // A fraction that never rises has no jump.
        let flat = vec![0.2; 41];
        assert!(
            peak_markers(&e, None, Some(&flat), 5)
                .unwrap()
                .sliding_jump
                .is_none()
        );
    }

    #[test]
    fn bad_series_name_their_argument() {
        let e = [0.0, 1.0, 2.0];
        assert!(matches!(
            peak_markers(&e, Some(&[0.0, 1.0]), None, 1),
            Err(AnalysisError::LengthMismatch {
                argument: "volumetric",
                ..
            })
        ));
        assert!(matches!(
            peak_markers(&e, None, Some(&[0.0, f64::NAN, 1.0]), 1),
            Err(AnalysisError::NonFinite {
                argument: "sliding",
                index: 1
            })
        ));
        assert!(matches!(
            peak_markers(&e, None, None, 2),
            Err(AnalysisError::InvalidParameter {
                argument: "marker_window",
                ..
            })
        ));
    }
}
