//! The `pygranhet._native` extension module: registration only; conversion lives in
//! `sim.rs`, `analysis.rs` and `files.rs` (shared conversions in `convert.rs`), the
//! error mapping in `errors.rs`.

use pyo3::prelude::*;

mod analysis;
mod biaxial;
mod convert;
mod errors;
mod files;
mod lammps;
mod sim;

/// The native module.
#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // The names of the codes of the time series' `phase` column, in code order.
    let phases: Vec<&str> = (0..)
        .map_while(|k| dem_core::io::phase_name(f64::from(k)))
        .collect();
    m.add("PHASES", pyo3::types::PyTuple::new(m.py(), phases)?)?;
    errors::register(m)?;
    m.add_class::<sim::Simulation>()?;
    m.add_function(wrap_pyfunction!(files::read_run, m)?)?;
    m.add_function(wrap_pyfunction!(files::read_snapshot, m)?)?;
    lammps::register(m)?;
    m.add_function(wrap_pyfunction!(biaxial::run_biaxial, m)?)?;
    m.add_function(wrap_pyfunction!(biaxial::resume_biaxial, m)?)?;
    m.add_function(wrap_pyfunction!(biaxial::resolve_scene, m)?)?;
    m.add_function(wrap_pyfunction!(biaxial::generate_specimen, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::heterogeneity, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::particle_strain, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::find_peaks, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::replicate_spread, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::replicate_peak_stats, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::linear_fit, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::love_weber_stress, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::force_chains, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::couple_stress_size_study, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::shear_band, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::band_evolution, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::consistency, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::packing_structure, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::fabric, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::analysis_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(analysis::validate_analysis_params, m)?)?;
    m.add_function(wrap_pyfunction!(sim::simulation_defaults, m)?)?;
    m.add_function(wrap_pyfunction!(errors::_panic_for_tests, m)?)?;
    Ok(())
}
