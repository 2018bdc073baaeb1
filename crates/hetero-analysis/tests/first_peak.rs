//! The first-peak detector of SPEC §5 on synthetic curves whose answer is known: a true
//! first peak before a softening and a later hardening, start-up transients, noise below
//! the threshold, monotone curves; the dilatancy and sliding markers; replicate spread
//! and replicate statistics.

use hetero_analysis::{
    PeakParams, SplitMix64, find_peaks, local_maxima, peak_markers, peak_report,
    replicate_peak_stats, replicate_spread,
};

/// 601 samples of axial strain on [0, 0.15]: spacing 2.5e-4.
const N: usize = 601;
const DE: f64 = 0.15 / (N - 1) as f64;

fn strain() -> Vec<f64> {
    (0..N).map(|i| i as f64 * DE).collect()
}

/// Uniform noise in [-a, a].
fn noise(rng: &mut SplitMix64, a: f64) -> f64 {
    a * (2.0 * rng.next_f64() - 1.0)
}

/// Piecewise-linear q [Pa] through `(strain, q)` knots.
fn polyline(knots: &[(f64, f64)], e: f64) -> f64 {
    let k = knots
        .windows(2)
        .find(|w| e <= w[1].0)
        .unwrap_or(&knots[knots.len() - 2..]);
    let ((e0, q0), (e1, q1)) = (k[0], k[1]);
    q0 + (q1 - q0) * (e - e0) / (e1 - e0)
}

/// Loading to 300 kPa at 2 % strain, softening to 240 kPa at 3 %, hardening to the global
/// maximum of 400 kPa at 12 %, a fall to 380 kPa at 15 %.
const SOFTENING: [(f64, f64); 5] = [
    (0.0, 0.0),
    (0.02, 3.0e5),
    (0.03, 2.4e5),
    (0.12, 4.0e5),
    (0.15, 3.8e5),
];

#[test]
fn true_first_peak_before_softening_and_hardening_is_found() {
    let e = strain();
    let clean: Vec<f64> = e.iter().map(|&x| polyline(&SOFTENING, x)).collect();
    let p = find_peaks(&e, &clean, &PeakParams::default()).unwrap();
    let f = p.first.expect("first peak");
    // Noiseless, the kink at 2 % is a sample (index 80): found exactly, with the drop to
    // the dip at 3 % (60 kPa) and the default threshold 2 % of 400 kPa.
    assert_eq!(f.index, 80);
    assert!((f.stress - 3.0e5).abs() < 1e-6 && (f.drop - 6.0e4).abs() < 1e-6);
    assert!((p.threshold - 8.0e3).abs() < 1e-9);
    assert_eq!(p.global.index, 480);
    for seed in 0..20 {
        let mut rng = SplitMix64::new(seed);
        let q: Vec<f64> = clean.iter().map(|&v| v + noise(&mut rng, 2e3)).collect();
        let p = find_peaks(&e, &q, &PeakParams::default()).unwrap();
        let f = p.first.expect("first peak under noise");
        // Noise of +-2 kPa can raise a neighbour above the kink by at most 4 kPa; q falls
        // 3.75 kPa per sample on the left and 1.5 kPa on the right, so the sampled maximum
        // moves at most 1 sample left or 2 right (5e-4 in strain); its q lies between the
        // kink's sample (>= 298 kPa) and the largest true value plus noise (302 kPa).
        // Every maximum before it, on the rising branch, falls by at most the 4 kPa noise
        // range before q exceeds it: below the 8 kPa threshold.
        assert!(
            (f.strain - 0.02).abs() <= 2.0 * DE + 1e-12,
            "seed {seed}: {}",
            f.strain
        );
        assert!((f.stress - 3.0e5).abs() <= 2e3, "seed {seed}: {}", f.stress);
        // The global maximum sits on slopes of 0.44 (left) and 0.17 kPa per sample
        // (right): 4 kPa of noise moves it at most 24 samples (6e-3).
        assert!((p.global.strain - 0.12).abs() < 6.1e-3, "seed {seed}");
    }
}

#[test]
fn start_up_wiggle_is_not_a_first_peak() {
    // A spike to 200 kPa at row 3 decaying onto the loading branch of the softening
    // curve above by row 8 (30 kPa there): a start-up transient.
    let e = strain();
    let mut q: Vec<f64> = e.iter().map(|&x| polyline(&SOFTENING, x)).collect();
    for (i, v) in [0.0, 7e4, 1.4e5, 2.0e5, 1.5e5, 1.0e5, 6e4, 4e4]
        .into_iter()
        .enumerate()
    {
        q[i] = v;
    }
    assert!(q[7] > q[8] && q[8] < q[9]);
    let with_rows = |r: usize| PeakParams {
        min_rows_before: r,
        ..Default::default()
    };
    // Counted from the first sample, the spike has 3 rows before it: a first peak only
    // when fewer than 4 are required.
    let startup = find_peaks(&e, &q, &with_rows(3)).unwrap().first.unwrap();
    assert_eq!(startup.index, 3);
    assert!(
        find_peaks(&e, &q, &with_rows(4))
            .unwrap()
            .first
            .unwrap()
            .index
            > 3
    );
    // With the default 10 rows the material peak at 2 % (index 80) is the first peak.
    let f = find_peaks(&e, &q, &PeakParams::default())
        .unwrap()
        .first
        .unwrap();
    assert_eq!(f.index, 80);
}

#[test]
fn maximum_on_the_decaying_tail_of_a_start_up_spike_is_not_a_first_peak() {
    // A spike to 300 kPa at row 3 decaying to 100 kPa at row 40, with a 2 kPa ripple at
    // row 12 (past the 10 rows), then a monotone rise to 400 kPa at the end. The ripple
    // falls far (to 100 kPa) before q exceeds it again, but rises only 2 kPa above its left:
    // its prominence is below the threshold, so the curve has no first peak.
    let e = strain();
    let mut q: Vec<f64> = (0..N)
        .map(|i| match i {
            0..=3 => 1.0e5 * i as f64,
            4..=40 => 3.0e5 - 2.0e5 * (i - 3) as f64 / 37.0,
            _ => 1.0e5 + 3.0e5 * (i - 40) as f64 / (N - 41) as f64,
        })
        .collect();
    q[12] = q[11] + 2e3;
    let ripple = local_maxima(&q)
        .into_iter()
        .find(|m| m.0 == 12)
        .expect("the ripple is a local maximum");
    assert!((ripple.1 - (q[12] - q[11])).abs() < 1e-6, "{ripple:?}");
    let p = find_peaks(&e, &q, &PeakParams::default()).unwrap();
    assert!(p.first.is_none(), "{:?}", p.first);
    assert_eq!(p.global.index, N - 1);
}

#[test]
fn noise_below_the_threshold_on_a_rising_curve_has_no_first_peak() {
    // q rises linearly to 400 kPa; noise of +-3 kPa: on a rising trend a maximum falls by
    // at most the noise range, 6 kPa, before q exceeds it again — below the 8 kPa
    // threshold (2 % of 400 kPa).
    let e = strain();
    for seed in 0..20 {
        let mut rng = SplitMix64::new(100 + seed);
        let q: Vec<f64> = e
            .iter()
            .map(|&x| 4e5 * x / 0.15 + noise(&mut rng, 3e3))
            .collect();
        let p = find_peaks(&e, &q, &PeakParams::default()).unwrap();
        assert!(p.first.is_none(), "seed {seed}: {:?}", p.first);
        assert!(p.threshold > 7.9e3 && p.threshold < 8.1e3);
        // The noise does make maxima: an absolute 1 kPa threshold with no fraction takes one.
        let low = PeakParams {
            prominence_fraction: 0.0,
            min_prominence: Some(1e3),
            ..Default::default()
        };
        assert!(
            find_peaks(&e, &q, &low).unwrap().first.is_some(),
            "seed {seed}"
        );
    }
}

#[test]
fn monotone_curves_have_no_first_peak() {
    let e = strain();
    let concave: Vec<f64> = e.iter().map(|&x| 4e5 * (1.0 - (-x / 0.01).exp())).collect();
    let linear: Vec<f64> = e.iter().map(|&x| 1e3 + 2e6 * x).collect();
    for q in [concave, linear] {
        let p = find_peaks(&e, &q, &PeakParams::default()).unwrap();
        assert!(p.first.is_none());
        assert_eq!(p.global.index, N - 1);
        assert_eq!(p.global.drop, 0.0);
    }
}

/// Volumetric strain (compression positive) whose slope is `K (e - E1) (e - E2)`:
/// compaction up to the maximum at `E1`, dilatancy after, at the fastest rate `-K
/// ((E2 - E1) / 2)^2 = -0.5` at the mid-strain 0.05.
const K: f64 = 312.5;
const E1: f64 = 0.01;
const E2: f64 = 0.09;

fn volumetric(e: f64) -> f64 {
    K * (e.powi(3) / 3.0 - (E1 + E2) * e * e / 2.0 + E1 * E2 * e)
}

#[test]
fn dilatancy_markers_on_a_known_volumetric_curve() {
    let e = strain();
    let v: Vec<f64> = e.iter().map(|&x| volumetric(x)).collect();
    let m = peak_markers(&e, Some(&v), None, 5).unwrap();
    let onset = m.dilatancy_onset.expect("onset");
    // Window 5 takes the secants over 6 and 4 intervals: for a cubic their mean exceeds
    // the slope by (7/6) DE^2 * 2K = 4.6e-5, which moves the zero by 4.6e-5 /
    // |slope'(E1)| = 4.6e-5 / 25 = 1.8e-6; the linear interpolation of the zero adds less
    // than 1e-8.
    assert!((onset.strain - E1).abs() < 1e-5, "{}", onset.strain);
    assert_eq!(onset.index, 40);
    assert!(
        (onset.value - volumetric(E1)).abs() < 1e-9,
        "{}",
        onset.value
    );
    let rate = m.max_dilatancy_rate.expect("rate");
    // The most negative slope: at 0.05 (index 200), -0.5 plus the same 4.6e-5 bias.
    assert_eq!(rate.index, 200);
    assert!((rate.value + 0.5).abs() < 1e-4, "{}", rate.value);
    assert!(m.sliding_jump.is_none());

    // With noise of +-1e-6 on eps_v the window-5 slope has noise below 1.6e-3, against
    // 6.25e-3 of true slope change per sample near E1: only the samples either side of
    // E1 can change sign, so the onset stays within a sample.
    for seed in 0..10 {
        let mut rng = SplitMix64::new(seed);
        let vn: Vec<f64> = v.iter().map(|&x| x + noise(&mut rng, 1e-6)).collect();
        let m = peak_markers(&e, Some(&vn), None, 5).unwrap();
        let onset = m.dilatancy_onset.unwrap();
        assert!(
            (onset.strain - E1).abs() < DE,
            "seed {seed}: {}",
            onset.strain
        );
        // Near 0.05 the slope rises as K d^2 at a distance d, against noise differences
        // of up to 3.2e-3: the minimum can move by sqrt(3.2e-3 / K) = 3.2e-3 in strain.
        let rate = m.max_dilatancy_rate.unwrap();
        assert!(
            (rate.strain - 0.05).abs() < 3.3e-3,
            "seed {seed}: {}",
            rate.strain
        );
        assert!(
            (rate.value + 0.5).abs() < 2e-3,
            "seed {seed}: {}",
            rate.value
        );
    }

    // A specimen that dilates from its first sample has no onset; its fastest dilatancy
    // is at the end of a steepening curve.
    let dilating: Vec<f64> = e.iter().map(|&x| -x * x).collect();
    let m = peak_markers(&e, Some(&dilating), None, 5).unwrap();
    assert!(m.dilatancy_onset.is_none());
    assert_eq!(m.max_dilatancy_rate.unwrap().index, N - 1);
    // One that only compacts has neither.
    let compacting: Vec<f64> = e.iter().map(|&x| 0.01 * x).collect();
    let m = peak_markers(&e, Some(&compacting), None, 5).unwrap();
    assert!(m.dilatancy_onset.is_none() && m.max_dilatancy_rate.is_none());
}

#[test]
fn sliding_jump_at_the_steepest_rise() {
    let e = strain();
    // A logistic rise of the sliding fraction from 0.05 to 0.30 centred on 2 % strain
    // (a sample): its steepest rise is symmetric about 2 %, so the largest increase
    // between consecutive samples is one of the two pairs around it.
    let s: Vec<f64> = e
        .iter()
        .map(|&x| 0.05 + 0.25 / (1.0 + (-(x - 0.02) / 1e-3).exp()))
        .collect();
    for w in [1, 5] {
        let j = peak_markers(&e, None, Some(&s), w)
            .unwrap()
            .sliding_jump
            .unwrap();
        assert!(
            (j.strain - 0.02).abs() <= 0.5 * DE + 1e-12,
            "w {w}: {}",
            j.strain
        );
        // Raw, the steepest pair rises 0.25 * DE / (4e-3) = 0.0156 (to 1 %).
        if w == 1 {
            assert!((j.value - 0.25 * DE / 4e-3).abs() < 2e-4, "{}", j.value);
        }
    }
    // A noisy step from 0.05 to 0.30 between samples 150 and 151 (noise +-0.01): the
    // window-5 increases of the step are 0.05 each against noise of at most 0.004 on
    // each, so the largest lies on one of the five, within 2.5 samples of the step.
    let mut rng = SplitMix64::new(9);
    let s: Vec<f64> = (0..N)
        .map(|i| if i <= 150 { 0.05 } else { 0.30 } + noise(&mut rng, 0.01))
        .collect();
    let j = peak_markers(&e, None, Some(&s), 5)
        .unwrap()
        .sliding_jump
        .unwrap();
    assert!(
        (j.strain - 150.5 * DE).abs() <= 2.5 * DE + 1e-12,
        "{}",
        j.strain
    );
    assert!((j.value - 0.05).abs() < 0.0041, "{}", j.value);
}

#[test]
fn report_carries_peaks_and_markers() {
    let e = strain();
    let q: Vec<f64> = e.iter().map(|&x| polyline(&SOFTENING, x)).collect();
    let v: Vec<f64> = e.iter().map(|&x| volumetric(x)).collect();
    let r = peak_report(&e, &q, Some(&v), None, &PeakParams::default()).unwrap();
    assert_eq!(r.first.unwrap().index, 80);
    assert_eq!(r.global.index, 480);
    assert!((r.markers.dilatancy_onset.unwrap().strain - E1).abs() < 1e-5);
    assert!(r.markers.sliding_jump.is_none());
}

#[test]
fn replicate_spread_of_known_curves() {
    // Three linear curves on different grids (linear interpolation is exact on them):
    // A = 1e5 + 1e6 e on [0, 0.1]; B = A + 3 kPa on [0.0005, 0.101]; C = A - 1 kPa +
    // 4e4 e on [0, 0.09]. On the common range [0.0005, 0.09] the spread is
    // 3 kPa + max(0, 1 kPa - 4e4 e): 3.98 kPa at its start, 3 kPa from e = 0.025 on.
    let ea: Vec<f64> = (0..=100).map(|i| i as f64 * 0.001).collect();
    let eb: Vec<f64> = (0..=67).map(|i| 0.0005 + i as f64 * 0.0015).collect();
    let ec: Vec<f64> = (0..=100).map(|i| i as f64 * 0.0009).collect();
    let a = |e: f64| 1e5 + 1e6 * e;
    let qa: Vec<f64> = ea.iter().map(|&e| a(e)).collect();
    let qb: Vec<f64> = eb.iter().map(|&e| a(e) + 3e3).collect();
    let qc: Vec<f64> = ec.iter().map(|&e| a(e) - 1e3 + 4e4 * e).collect();
    let s = replicate_spread(&[(&ea, &qa), (&eb, &qb), (&ec, &qc)]).unwrap();
    assert_eq!(s.n_replicates, 3);
    assert_eq!(s.strain[0], 0.0005);
    assert_eq!(*s.strain.last().unwrap(), ec[100]);
    assert!(s.strain.windows(2).all(|w| w[1] > w[0]));
    // Rounding of values near 2e5 Pa is about 3e-11 Pa.
    assert!((s.max - 3980.0).abs() < 1e-6, "{}", s.max);
    assert_eq!(s.strain_at_max, 0.0005);
    // Fewer than a third of the grid lies below 0.025, so the median is the plateau.
    assert!((s.median - 3000.0).abs() < 1e-6, "{}", s.median);
    for (&x, &d) in s.strain.iter().zip(&s.spread) {
        let expect = 3e3 + (1e3 - 4e4 * x).max(0.0);
        assert!((d - expect).abs() < 1e-6, "at {x}: {d} vs {expect}");
    }
}

#[test]
fn replicate_statistics_of_first_peaks() {
    let st = replicate_peak_stats(&[[0.02, 3.0e5], [0.022, 3.1e5], [0.018, 2.9e5]]).unwrap();
    assert_eq!(st.n, 3);
    assert!((st.mean_strain - 0.02).abs() < 1e-15 && (st.mean_stress - 3.0e5).abs() < 1e-9);
    // Sample standard deviations: sqrt((2 * 0.002^2) / 2) = 0.002 and 10 kPa.
    assert!((st.std_strain - 0.002).abs() < 1e-15, "{}", st.std_strain);
    assert!((st.std_stress - 1.0e4).abs() < 1e-9, "{}", st.std_stress);
    let one = replicate_peak_stats(&[[0.02, 3.0e5]]).unwrap();
    assert_eq!((one.n, one.mean_stress), (1, 3.0e5));
    assert!(one.std_strain.is_nan() && one.std_stress.is_nan());
}
