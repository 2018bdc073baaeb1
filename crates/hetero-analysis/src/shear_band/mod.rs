//! Shear bands from the strain field, deformation modes, and the heterogeneity–strain consistency (SPEC §3).

mod band;
mod consistency;
mod modes;

pub use band::{
    BandSnapshot, BandThreshold, DominantBand, FOLLOW_TOLERANCE, MohrCoulomb, ShearBand,
    SnapshotBands, band_along, band_evolution, band_mask, compare_mohr_coulomb, dominant_band,
    mobilized_friction_angle, mohr_coulomb_inclination, otsu_threshold, principal_axis, shear_band,
};
pub use consistency::{
    CellGrid, CoarseField, Consistency, Correlation, coarse_grain, correlation,
    heterogeneity_strain_consistency,
};
pub use modes::{BandPart, DeformationMode, ModeParams, ModeReport, classify_deformation};
