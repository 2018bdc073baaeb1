//! Micromechanics analysis of 2D granular packings on plain arrays.
//!
//! Every function takes positions `&[[f64; 2]]` [m], radii `&[f64]` [m], contact lists and
//! wall geometry — no simulation types — so specimens from any source (this workspace's
//! engine, LAMMPS, PFC, image analysis) can be analysed. Formulas follow the project
//! specification (heterogeneity §1, particle strain and shear bands §3, force chains §4,
//! first peak §5, couple stress §6).
//!
//! Conventions: SI units; tensors are tension-positive inside the crate and reported
//! compression-positive through [`to_compression_positive`] / [`principal_stress`]; 2D
//! stresses divide by the out-of-plane thickness `t` (1 m by convention). Parallel loops
//! use rayon and write per-item results or reduce over fixed chunks in a fixed order, so
//! every result is bitwise identical for any thread count.

mod error;
mod geometry;
mod neighbors;
mod rng;
mod validate;

pub use error::{AnalysisError, Result};
pub use geometry::{
    Boundary, Mat2, Principal, Wall, ZERO2, add, outer, principal_stress, scale, skew, sym,
    to_compression_positive,
};
pub use neighbors::{Neighborhoods, contact_neighbors, delaunay_neighbors, k_nearest};
pub use rng::SplitMix64;
