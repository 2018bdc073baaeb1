//! Micromechanics analysis of 2D granular packings on plain arrays.
//!
//! Every function takes positions `&[[f64; 2]]` [m], radii `&[f64]` [m], contact lists and
//! wall geometry — no simulation types — so specimens from any source (this workspace's
//! engine, LAMMPS, PFC, image analysis) can be analysed. Formulas follow the project
//! specification (heterogeneity §1, particle strain and shear bands §3, force chains §4,
//! first peak, its markers and replicate statistics §5, couple stress §6, the packing's
//! covariates of the heterogeneity study §9).
//!
//! Conventions: SI units; tensors are tension-positive inside the crate and reported
//! compression-positive through [`to_compression_positive`] / [`principal_stress`]; 2D
//! stresses divide by the out-of-plane thickness `t` (1 m by convention). Parallel loops
//! use rayon and write per-item results or reduce over fixed chunks in a fixed order, so
//! every result is bitwise identical for any thread count.
//!
//! Periodic sides: a [`PeriodicBox`] gives the periodic extent of each axis. The
//! contact-based analyses (stresses, force chains, couple stress) take it with the contacts
//! ([`Contacts::with_periodic`]); the neighbour-based ones have `_periodic` forms
//! ([`k_nearest_periodic`], [`delaunay_neighbors_periodic`], [`heterogeneity_periodic`],
//! [`particle_strain_periodic`], ...). Every branch vector is then a minimum image and
//! neighbours are found across the sides; without a periodic axis every result is the
//! same, bit for bit.
//!
//! ```
//! use hetero_analysis::{Boundary, HeterogeneityParams, heterogeneity};
//!
//! // A 20 x 20 hexagonal packing of disks of diameter 0.01 m between walls.
//! let d = 0.01;
//! let mut positions = Vec::new();
//! for j in 0..20 {
//!     for i in 0..20 {
//!         let shift = if j % 2 == 1 { 0.5 * d } else { 0.0 };
//!         positions.push([d + i as f64 * d + shift, d + j as f64 * d * 3f64.sqrt() / 2.0]);
//!     }
//! }
//! let radii = vec![0.5 * d; positions.len()];
//! let walls = Boundary::Box { min: [0.5 * d, 0.5 * d], max: [21.0 * d, 17.5 * d] };
//! let h = heterogeneity(&positions, &radii, &walls, &HeterogeneityParams::default())?;
//! // The perfect lattice away from the walls has no heterogeneity.
//! assert!(h.mean_h_r < 1e-12 && h.mean_h_t < 1e-12);
//! assert!(h.n_included > 100 && h.n_included < positions.len());
//! # Ok::<(), hetero_analysis::AnalysisError>(())
//! ```

mod contacts;
mod couple_stress;
mod error;
mod fabric;
mod force_chains;
mod geometry;
mod heterogeneity;
mod neighbors;
mod packing;
mod peak;
mod periodic;
mod rng;
mod shear_band;
mod strain;
mod stress;
mod validate;

pub use contacts::Contacts;
pub use couple_stress::{
    CoupleInvariants, RegionCoupleStress, SizeStudy, SizeStudyParams, couple_invariants,
    couple_stress_size_study, particle_couple_stress, region_couple_stress,
    region_couple_stress_about,
};
pub use error::{AnalysisError, Result};
pub use fabric::{Fabric, fabric};
pub use force_chains::{
    ContactNetwork, ForceChain, ForceChainParams, ForceChains, force_chains, strong_network,
};
pub use geometry::{
    Boundary, Mat2, Principal, Wall, ZERO2, add, outer, principal_stress, scale, skew, sym,
    to_compression_positive,
};
pub use heterogeneity::{
    Heterogeneity, HeterogeneityParams, Histogram, degree, heterogeneity, heterogeneity_periodic,
    heterogeneity_with_neighbors, heterogeneity_with_neighbors_periodic, histogram, shell_degrees,
};
pub use neighbors::{
    Neighborhoods, contact_neighbors, delaunay_neighbors, delaunay_neighbors_periodic, k_nearest,
    k_nearest_periodic,
};
pub use packing::{PackingParams, PackingStructure, packing_structure};
pub use peak::{
    LinearFit, Marker, Peak, PeakMarkers, PeakParams, PeakReport, Peaks, ReplicatePeakStats,
    ReplicateSpread, find_peaks, linear_fit, local_maxima, moving_average, peak_markers,
    peak_report, replicate_peak_stats, replicate_spread,
};
pub use periodic::PeriodicBox;
pub use rng::SplitMix64;
pub use shear_band::{
    BandPart, BandSnapshot, BandThreshold, CellGrid, CoarseField, Consistency, Correlation,
    DeformationMode, DominantBand, FOLLOW_TOLERANCE, ModeParams, ModeReport, MohrCoulomb,
    ShearBand, SnapshotBands, band_along, band_evolution, band_mask, classify_deformation,
    coarse_grain, compare_mohr_coulomb, correlation, dominant_band,
    heterogeneity_strain_consistency, mobilized_friction_angle, mohr_coulomb_inclination,
    otsu_threshold, principal_axis, shear_band,
};
pub use strain::{
    LocalStrain, ParticleStrain, StrainParams, best_fit_deformation, incremental_strain,
    incremental_strain_periodic, particle_strain, particle_strain_periodic,
};
pub use stress::{
    DEFAULT_THICKNESS, Region, RegionStress, Weighting, check_thickness, love_weber_contact_sum,
    love_weber_stress, love_weber_stress_weighted, particle_moment_sums, particle_stress,
    strip_fraction, wall_stress,
};
