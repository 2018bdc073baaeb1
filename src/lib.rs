//! granhet: 2D DEM simulation of granular assemblies and the micromechanics of their
//! heterogeneity. This crate re-exports the engine and the analysis crates.

pub use dem_core as dem;
pub use hetero_analysis as analysis;
