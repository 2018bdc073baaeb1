//! Shear-band geometry, deformation-mode classification of synthetic strain fields, and heterogeneity–strain consistency.

mod common;

use common::*;
use hetero_analysis::{
    AnalysisError, BandSnapshot, BandThreshold, Boundary, CellGrid, DeformationMode,
    HeterogeneityParams, ModeParams, SplitMix64, band_evolution, classify_deformation,
    heterogeneity, heterogeneity_strain_consistency, shear_band,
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
        let band = shear_band(&pos, &eps, None, BandThreshold::default()).unwrap();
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
        let band = shear_band(&pos, &eps, None, BandThreshold::default()).unwrap();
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
        let band = shear_band(&pos, &eps, None, BandThreshold::default()).unwrap();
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
    let band = shear_band(&pos, &eps, None, BandThreshold::default()).unwrap();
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
    let ev = band_evolution(&snaps, BandThreshold::default(), &ModeParams::default()).unwrap();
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
        band_evolution(&[], BandThreshold::default(), &ModeParams::default()).unwrap_err(),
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
