//! granhet: 2D DEM simulation of granular assemblies and the micromechanics of their
//! heterogeneity. This crate re-exports the engine (`dem`) and the analysis
//! (`analysis`) crates and holds what the `granhet` command runs.

pub use dem_core as dem;
pub use hetero_analysis as analysis;

pub mod biaxial;
pub mod demo;
