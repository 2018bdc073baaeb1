//! Shear-band geometry, deformation-mode classification of synthetic strain fields, and heterogeneity–strain consistency.

mod common;

use common::*;
use hetero_analysis::{
    AnalysisError, BandSnapshot, BandThreshold, Boundary, CellGrid, DeformationMode,
    HeterogeneityParams, ModeParams, SplitMix64, band_evolution, classify_deformation,
    dominant_band, heterogeneity, heterogeneity_strain_consistency, shear_band,
};

/// A jittered hexagonal packing of unit disks, about 60 x 87 diameters.
fn packing() -> (Vec<[f64; 2]>, Vec<f64>) {
    let pos = jitter(&hex_lattice(60, 100, 1.0, 0.0, [0.0, 0.0]), 0.1, 21);
    let r = vec![0.5; pos.len()];
    (pos, r)
}

/// Distance from `x` to the line through `c` at angle `a`.
fn dist_to_line(x: [f64; 2], c: [f64; 2], a: f64) -> f64 {
    ((x[0] - c[0]) * -a.sin() + (x[1] - c[1]) * a.cos()).abs()
}

/// Background 0.01 plus Gaussian noise (sd 0.002) plus, for each band angle, a ridge of
/// height 0.05 and standard width `w` diameters through the specimen centre.
fn field(pos: &[[f64; 2]], bands: &[f64], w: f64, seed: u64) -> Vec<f64> {
    let mut rng = SplitMix64::new(seed);
    let c = [30.0, 43.0];
    pos.iter()
        .map(|&x| {
            let ridge = bands
                .iter()
                .map(|&a| (-(dist_to_line(x, c, a) / w).powi(2) / 2.0).exp())
                .fold(0.0, f64::max);
            0.01 + 0.05 * ridge + 0.002 * rng.normal()
        })
        .collect()
}

#[test]
fn single_band_geometry_and_mode() {
    let (pos, r) = packing();
    let a = 60f64.to_radians();
    for seed in 0..3 {
        let eps = field(&pos, &[a], 1.5, seed);
        let band = shear_band(&pos, &eps, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
        // The ridge is ~100 diameters long; its inclination within 2 degrees.
        let inc = band.inclination.unwrap();
        assert!(
            (inc - a).abs() < 2f64.to_radians(),
            "inclination {}",
            inc.to_degrees()
        );
        // Particles above mean + 2 std lie within ~1.9 w of the ridge line, a strip of
        // width ~2 * 1.9 * 1.5 = 5.7, i.e. a thickness between 3 and 7 diameters.
        let t = band.thickness.unwrap();
        assert!(t > 3.0 && t < 7.0, "thickness {t}");
        let m = classify_deformation(&pos, &r, &band.mask, &ModeParams::default()).unwrap();
        assert_eq!(
            m.mode,
            DeformationMode::SingleBand,
            "seed {seed}: {:?}",
            m.orientations
        );
        assert!((m.orientations[0] - a).abs() < 5f64.to_radians());
    }
}

#[test]
fn crossing_bands_are_classified_as_crossing() {
    let (pos, r) = packing();
    for (a1, a2) in [(60.0f64, 120.0f64), (50.0, 130.0), (30.0, 100.0)] {
        let eps = field(&pos, &[a1.to_radians(), a2.to_radians()], 1.5, 4);
        let band = shear_band(&pos, &eps, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
        let m = classify_deformation(&pos, &r, &band.mask, &ModeParams::default()).unwrap();
        assert_eq!(
            m.mode,
            DeformationMode::CrossingBands,
            "{a1}/{a2}: {:?}",
            m.orientations
        );
        for want in [a1, a2] {
            assert!(
                m.orientations
                    .iter()
                    .any(|o| (o.to_degrees() - want).abs() < 6.0),
                "{want} not among {:?}",
                m.orientations
                    .iter()
                    .map(|o| o.to_degrees())
                    .collect::<Vec<_>>()
            );
        }
    }
}

#[test]
fn uniform_field_is_diffuse() {
    let (pos, r) = packing();
    for seed in 0..5 {
        let eps = field(&pos, &[], 1.5, seed);
        let band = shear_band(&pos, &eps, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
        // Gaussian noise: ~2.3 % above mean + 2 std, scattered.
        assert!(band.fraction > 0.01 && band.fraction < 0.04);
        let m = classify_deformation(&pos, &r, &band.mask, &ModeParams::default()).unwrap();
        assert_eq!(m.mode, DeformationMode::DiffuseBulging, "seed {seed}");
    }
    // A smooth bulge (strain growing with distance from the vertical axis) has no band.
    let eps: Vec<f64> = pos
        .iter()
        .map(|x| 0.01 + 1e-5 * (x[0] - 30.0).powi(2))
        .collect();
    let band = shear_band(&pos, &eps, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
    let m = classify_deformation(&pos, &r, &band.mask, &ModeParams::default()).unwrap();
    // Its band mask is two vertical strips along the side walls, not shear bands.
    assert_eq!(
        m.mode,
        DeformationMode::DiffuseBulging,
        "{:?}",
        m.orientations
    );
    let keep_all = ModeParams {
        axis_exclusion_deg: 0.0,
        ..Default::default()
    };
    let m = classify_deformation(&pos, &r, &band.mask, &keep_all).unwrap();
    assert_eq!(m.mode, DeformationMode::SingleBand);
    assert!((m.orientations[0].to_degrees() - 90.0).abs() < 5.0);
}

/// A band forming then widening: diffuse, then single band, in order, over snapshots.
#[test]
fn band_statistics_over_snapshots() {
    let (pos, r) = packing();
    let a = 55f64.to_radians();
    let e0 = field(&pos, &[], 1.5, 1);
    let e1 = field(&pos, &[a], 1.0, 2);
    let e2 = field(&pos, &[a], 2.5, 3);
    let snaps: Vec<BandSnapshot> = [&e0, &e1, &e2]
        .iter()
        .map(|e| BandSnapshot {
            positions: &pos,
            radii: &r,
            max_shear: e,
            include: None,
        })
        .collect();
    let ev = band_evolution(
        &snaps,
        BandThreshold::MeanPlusStd(2.0),
        &ModeParams::default(),
    )
    .unwrap();
    let modes: Vec<DeformationMode> = ev.iter().map(|s| s.mode.mode).collect();
    assert_eq!(
        modes,
        vec![
            DeformationMode::DiffuseBulging,
            DeformationMode::SingleBand,
            DeformationMode::SingleBand
        ]
    );
    assert!(ev[2].band.thickness.unwrap() > ev[1].band.thickness.unwrap());
    assert!(matches!(
        band_evolution(&[], BandThreshold::MeanPlusStd(2.0), &ModeParams::default()).unwrap_err(),
        AnalysisError::EmptyRegion {
            argument: "snapshots",
            ..
        }
    ));
}

#[test]
fn heterogeneity_and_strain_consistency() {
    let pos = jitter(&hex_lattice(60, 70, 1.0, 0.0, [0.5, 0.5]), 0.15, 8);
    let r = vec![0.5; pos.len()];
    let b = Boundary::Box {
        min: [0.0, 0.0],
        max: [61.0, 61.0],
    };
    let h = heterogeneity(&pos, &r, &b, &HeterogeneityParams::default()).unwrap();
    let inc = h.included_mask();
    let grid = CellGrid::with_cell_size([0.0, 0.0], [61.0, 61.0], 6.0);
    // Strain proportional to the heterogeneity (plus a constant): correlation exactly 1
    // (to rounding, 1e-12), per particle and for the cell means.
    let prop: Vec<f64> = h.h_r.iter().map(|v| 0.5 + 3.0 * v).collect();
    let c = heterogeneity_strain_consistency(&pos, &h.h_r, &prop, Some(&inc), &grid).unwrap();
    assert!(
        (c.per_particle.pearson - 1.0).abs() < 1e-12
            && (c.per_particle.spearman - 1.0).abs() < 1e-12
    );
    assert!((c.coarse.pearson - 1.0).abs() < 1e-12 && (c.coarse.spearman - 1.0).abs() < 1e-12);
    assert_eq!(c.per_particle.n, h.n_included);
    assert!(c.coarse.n >= 80);
    // An independent field: |r| below 4 standard errors (1/sqrt(n)).
    let mut rng = SplitMix64::new(77);
    let indep: Vec<f64> = pos.iter().map(|_| rng.normal()).collect();
    let c = heterogeneity_strain_consistency(&pos, &h.h_t, &indep, Some(&inc), &grid).unwrap();
    let se = 1.0 / (c.per_particle.n as f64).sqrt();
    assert!(
        c.per_particle.pearson.abs() < 4.0 * se && c.per_particle.spearman.abs() < 4.0 * se,
        "{c:?}"
    );
    let se = 1.0 / (c.coarse.n as f64).sqrt();
    assert!(
        c.coarse.pearson.abs() < 4.0 * se && c.coarse.spearman.abs() < 4.0 * se,
        "{c:?}"
    );
    // A constant strain has no correlation to report: typed error naming it.
    let flat = vec![0.1; pos.len()];
    assert!(matches!(
        heterogeneity_strain_consistency(&pos, &h.h_r, &flat, Some(&inc), &grid).unwrap_err(),
        AnalysisError::ZeroVariance {
            argument: "strain",
            ..
        }
    ));
    assert!(matches!(
        heterogeneity_strain_consistency(&pos, &h.h_r, &flat[..10], None, &grid).unwrap_err(),
        AnalysisError::LengthMismatch {
            argument: "strain",
            ..
        }
    ));
    let none = vec![false; pos.len()];
    assert!(matches!(
        heterogeneity_strain_consistency(&pos, &h.h_r, &prop, Some(&none), &grid).unwrap_err(),
        AnalysisError::EmptyRegion { .. }
    ));
}

/// A small specimen, as a 361-disk biaxial test's: a jittered hexagonal packing of
/// unit disks, 15 across and 26 rows (390 disks, about 15 x 22 diameters).
fn small_packing() -> (Vec<[f64; 2]>, Vec<f64>) {
    let pos = jitter(&hex_lattice(15, 26, 1.0, 0.0, [0.0, 0.0]), 0.1, 5);
    let r = vec![0.5; pos.len()];
    (pos, r)
}

/// A strain field of a small specimen: a background `|N(0, 0.01)| + 0.002` (most
/// particles barely strained, as in the rigid blocks either side of a band) and, on
/// the strips of width `w` through the centre at `angles` (rad), `0.05 (1 + 0.3 N)`
/// (at least 0.01). Returns the field and which particles are in a strip.
fn small_field(pos: &[[f64; 2]], angles: &[f64], w: f64, seed: u64) -> (Vec<f64>, Vec<bool>) {
    let mut rng = SplitMix64::new(seed);
    let n = pos.len() as f64;
    let c = [
        pos.iter().map(|p| p[0]).sum::<f64>() / n,
        pos.iter().map(|p| p[1]).sum::<f64>() / n,
    ];
    let mut truth = Vec::with_capacity(pos.len());
    let eps = pos
        .iter()
        .map(|&x| {
            let inside = angles.iter().any(|&a| dist_to_line(x, c, a) < w / 2.0);
            truth.push(inside);
            let background = (0.01 * rng.normal()).abs() + 0.002;
            let band = (0.05 * (1.0 + 0.3 * rng.normal())).max(0.01);
            if inside { band } else { background }
        })
        .collect();
    (eps, truth)
}

fn precision_recall(mask: &[bool], truth: &[bool]) -> (f64, f64) {
    let hit = mask.iter().zip(truth).filter(|(m, t)| **m && **t).count() as f64;
    let found = mask.iter().filter(|m| **m).count().max(1) as f64;
    let real = truth.iter().filter(|t| **t).count().max(1) as f64;
    (hit / found, hit / real)
}

/// Each of `wants` (rad) among the mode's orientations, within 6 degrees.
fn has_orientations(m: &hetero_analysis::ModeReport, wants: &[f64], case: &str) {
    for &want in wants {
        assert!(
            m.orientations
                .iter()
                .any(|&o| angle_gap(o, want) < 6f64.to_radians()),
            "{case}: {:?}",
            m.orientations
                .iter()
                .map(|o| o.to_degrees())
                .collect::<Vec<_>>()
        );
    }
}

fn angle_gap(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(std::f64::consts::PI);
    d.min(std::f64::consts::PI - d)
}

#[test]
fn otsu_finds_a_band_of_known_angle_and_width_on_a_small_specimen() {
    let (pos, r) = small_packing();
    let params = ModeParams::default();
    let mut k_std_recall = Vec::new();
    for deg in [30.0f64, 60.0, 120.0, 150.0] {
        let a = deg.to_radians();
        for w in [2.0, 4.0] {
            for seed in 0..3 {
                let (eps, truth) = small_field(&pos, &[a], w, seed);
                let band = shear_band(&pos, &eps, None, BandThreshold::Otsu).unwrap();
                let (p, rec) = precision_recall(&band.mask, &truth);
                let case =
                    format!("{deg} deg, w {w}, seed {seed}: precision {p:.3}, recall {rec:.3}");
                // Measured: precision 0.930 and recall 0.825 at worst (the fields are
                // seeded: these bounds are the figures the docs quote).
                assert!(p >= 0.93 && rec >= 0.82, "{case}");
                let m = classify_deformation(&pos, &r, &band.mask, &params).unwrap();
                assert_eq!(m.mode, DeformationMode::SingleBand, "{case}");
                let d = dominant_band(&pos, &m).expect("a band");
                // The inclination, in [0, 180) so that 60 and 120 are told apart,
                // within 6 degrees (the strip on a lattice of 15 x 22 diameters).
                assert!(
                    angle_gap(d.inclination, a) < 6f64.to_radians(),
                    "{case}: inclination {:.1}",
                    d.inclination.to_degrees()
                );
                assert!((0.0..std::f64::consts::PI).contains(&d.inclination));
                // sqrt(12) std across a strip of width w filled by lattice rows.
                assert!(
                    d.thickness > 0.5 * w && d.thickness < 1.5 * w,
                    "{case}: thickness {:.2}",
                    d.thickness
                );
                let old = shear_band(&pos, &eps, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
                k_std_recall.push(precision_recall(&old.mask, &truth).1);
            }
        }
    }
    // Why Otsu is the default: the band inflates the std, so mean + 2 std keeps a
    // fraction of it (measured 0.44 on average here; Otsu's recall is 0.82 at least).
    let mean = k_std_recall.iter().sum::<f64>() / k_std_recall.len() as f64;
    assert!(mean < 0.6, "mean + 2 std recall {mean:.2}");
}

#[test]
fn otsu_tells_crossing_bands_and_noise_apart_on_a_small_specimen() {
    let (pos, r) = small_packing();
    let params = ModeParams::default();
    for (seed, (d1, d2)) in (0..3).map(|s| (s, (60.0f64, 120.0f64))) {
        let (a1, a2) = (d1.to_radians(), d2.to_radians());
        let (eps, truth) = small_field(&pos, &[a1, a2], 3.0, seed);
        let band = shear_band(&pos, &eps, None, BandThreshold::Otsu).unwrap();
        let (p, rec) = precision_recall(&band.mask, &truth);
        assert!(p >= 0.85 && rec >= 0.7, "seed {seed}: {p:.2} {rec:.2}");
        let m = classify_deformation(&pos, &r, &band.mask, &params).unwrap();
        assert_eq!(
            m.mode,
            DeformationMode::CrossingBands,
            "{d1}/{d2}, seed {seed}"
        );
        // mean + 2 std keeps too little of an X to find it.
        let old = shear_band(&pos, &eps, None, BandThreshold::MeanPlusStd(2.0)).unwrap();
        let mo = classify_deformation(&pos, &r, &old.mask, &params).unwrap();
        assert_ne!(
            mo.mode,
            DeformationMode::CrossingBands,
            "mean + 2 std, seed {seed}"
        );
        has_orientations(&m, &[a1, a2], &format!("seed {seed}"));
        // The strongest arm is the band reported.
        let d = dominant_band(&pos, &m).unwrap();
        assert_eq!(d.inclination, m.orientations[0]);

        // Background only: Otsu splits it anyway, into scattered halves; no band.
        let (eps, _) = small_field(&pos, &[], 3.0, seed);
        let band = shear_band(&pos, &eps, None, BandThreshold::Otsu).unwrap();
        let m = classify_deformation(&pos, &r, &band.mask, &params).unwrap();
        assert_eq!(
            m.mode,
            DeformationMode::DiffuseBulging,
            "noise, seed {seed}"
        );
        assert!(dominant_band(&pos, &m).is_none());
    }
}

#[test]
fn otsu_threshold_splits_two_populations_exactly() {
    // 0.01 x 80 and 0.05 x 20 (two classes): the split is between them.
    let mut v = vec![0.01; 80];
    v.extend(vec![0.05; 20]);
    let t = hetero_analysis::otsu_threshold(&v).unwrap();
    assert!((t - 0.03).abs() < 1e-15);
    let (m, t2) = hetero_analysis::band_mask(&v, None, BandThreshold::Otsu).unwrap();
    assert_eq!(t2, t);
    assert_eq!(m.iter().filter(|b| **b).count(), 20);
    // Nothing to split: no band.
    let (m, t) = hetero_analysis::band_mask(&[0.02; 5], None, BandThreshold::Otsu).unwrap();
    assert!(t.is_infinite() && !m.iter().any(|b| *b));
    assert!(hetero_analysis::otsu_threshold(&[1.0]).is_none());
    assert!(hetero_analysis::otsu_threshold(&[f64::NAN, 2.0]).is_none());
}

/// Two conjugate bands trading strength: the band followed keeps its orientation
/// instead of jumping to the conjugate (what made a track swing 94 -> 50 -> 95).
#[test]
fn band_evolution_follows_a_band_through_its_conjugate_growing() {
    let (pos, r) = small_packing();
    let (a, b) = (60f64.to_radians(), 120f64.to_radians());
    // A field of two strips: `wa` wide at 60 degrees, `wb` at 120.
    let two = |wa: f64, wb: f64, seed: u64| {
        let (ea, _) = small_field(&pos, &[a], wa, seed);
        let (eb, _) = small_field(&pos, &[b], wb, seed + 10);
        ea.iter()
            .zip(&eb)
            .map(|(x, y)| x.max(*y))
            .collect::<Vec<f64>>()
    };
    let fields = [two(4.0, 2.0, 1), two(3.0, 3.0, 2), two(2.0, 4.0, 3)];
    let snaps: Vec<BandSnapshot> = fields
        .iter()
        .map(|f| BandSnapshot {
            positions: &pos,
            radii: &r,
            max_shear: f,
            include: None,
        })
        .collect();
    let ev = band_evolution(&snaps, BandThreshold::Otsu, &ModeParams::default()).unwrap();
    for (k, e) in ev.iter().enumerate() {
        assert_eq!(e.mode.mode, DeformationMode::CrossingBands, "snapshot {k}");
        let d = e.dominant.as_ref().expect("a band");
        assert!(
            angle_gap(d.inclination, a) < 8f64.to_radians(),
            "snapshot {k}: followed {:.1}, orientations {:?}",
            d.inclination.to_degrees(),
            e.mode
                .orientations
                .iter()
                .map(|o| o.to_degrees())
                .collect::<Vec<_>>()
        );
    }
    // The last snapshot alone: its strongest band is the conjugate.
    let last = &ev[2].mode;
    assert!(
        angle_gap(last.orientations[0], b) < 8f64.to_radians(),
        "{:?}",
        last.orientations
    );
}

/// A connected X at 65/115, whose whole part is elongated along the vertical (variance
/// ratio about tan^2 65 = 4.6): the arms' own neighbourhoods give their orientations,
/// not the part's 90 degrees (which the axis exclusion would drop as diffuse). It
/// needs room: on 15 x 22 diameters the two arms, 50 degrees apart, lie within one
/// 5-diameter neighbourhood along most of their length and read as one wedge at 90
/// (diffuse); on 30 x 43 they separate. At 70/110 they do not, even there.
#[test]
fn a_steep_x_keeps_its_two_arms_where_they_separate() {
    let pos = jitter(&hex_lattice(30, 50, 1.0, 0.0, [0.0, 0.0]), 0.1, 5);
    let r = vec![0.5; pos.len()];
    for seed in 0..3 {
        let (a1, a2) = (65f64.to_radians(), 115f64.to_radians());
        let (eps, _) = small_field(&pos, &[a1, a2], 3.0, seed);
        let band = shear_band(&pos, &eps, None, BandThreshold::Otsu).unwrap();
        let m = classify_deformation(&pos, &r, &band.mask, &ModeParams::default()).unwrap();
        assert_eq!(m.mode, DeformationMode::CrossingBands, "seed {seed}");
        has_orientations(&m, &[a1, a2], &format!("seed {seed}"));
    }
}
