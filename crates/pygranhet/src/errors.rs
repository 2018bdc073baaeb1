//! The one mapping from Rust errors to Python exceptions, all under `GranhetError`.
//! The same tree is declared in `python/pygranhet/_native.pyi`.

use dem_core::DemError;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

pyo3::create_exception!(
    _native,
    GranhetError,
    PyException,
    "Base class of every error granhet raises from Rust."
);
pyo3::create_exception!(
    _native,
    SceneError,
    GranhetError,
    "A scene parameter, particle or wall is invalid; nothing was run."
);
pyo3::create_exception!(
    _native,
    SimulationError,
    GranhetError,
    "A running simulation blew up (overlap beyond the limit, non-finite value, time step above critical, energy growth); the message says where and when."
);

pyo3::create_exception!(
    _native,
    AnalysisError,
    GranhetError,
    "An analysis input is invalid (mismatched lengths, non-finite or duplicate points, k too large, empty region); the message names the argument."
);

pyo3::create_exception!(
    _native,
    FileError,
    GranhetError,
    "A run file cannot be read (missing, not a granhet file, damaged); the message names the path."
);

/// Adds the exception classes to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("GranhetError", py.get_type::<GranhetError>())?;
    m.add("SceneError", py.get_type::<SceneError>())?;
    m.add("SimulationError", py.get_type::<SimulationError>())?;
    m.add("AnalysisError", py.get_type::<AnalysisError>())?;
    m.add("FileError", py.get_type::<FileError>())?;
    Ok(())
}

/// Maps an engine error to its Python exception, keeping the engine's message.
pub fn to_py(e: DemError) -> PyErr {
    let msg = e.to_string();
    match e {
        DemError::ExcessiveOverlap { .. }
        | DemError::NonFinite { .. }
        | DemError::TimeStepTooLarge { .. }
        | DemError::EnergyGrowth { .. } => SimulationError::new_err(msg),
        DemError::InvalidParameter { .. }
        | DemError::InvalidParticle { .. }
        | DemError::LengthMismatch { .. }
        | DemError::InvalidWall { .. }
        | DemError::WallsCross { .. }
        | DemError::ParticleOutsideWall { .. }
        | DemError::ParticleOutsideBox { .. }
        | DemError::IndexOutOfRange { .. } => SceneError::new_err(msg),
    }
}

/// Maps an analysis error to `AnalysisError`, keeping its message (which names the
/// argument).
pub fn analysis_to_py(e: hetero_analysis::AnalysisError) -> PyErr {
    AnalysisError::new_err(e.to_string())
}
