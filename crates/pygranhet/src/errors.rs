//! The one mapping from Rust errors to Python exceptions, all under `GranhetError`.
//! The same tree is declared in `python/pygranhet/_native.pyi`.

use dem_core::DemError;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};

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

/// The docstring of `AnalysisError`.
const ANALYSIS_ERROR_DOC: &str = "An analysis input or parameter is invalid (mismatched lengths, non-finite or duplicate points, k too large, empty region, a parameter out of range); the message names the argument. A `ValueError` too, so a bad parameter raises the same exception whether the analysis's constructor or its computation finds it.";

/// `AnalysisError(GranhetError, ValueError)`, made once per interpreter: two bases,
/// which `create_exception!` cannot declare.
static ANALYSIS_ERROR: PyOnceLock<Py<PyType>> = PyOnceLock::new();

fn analysis_error_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    let ty = ANALYSIS_ERROR.get_or_try_init(py, || {
        let bases = PyTuple::new(
            py,
            [py.get_type::<GranhetError>(), py.get_type::<PyValueError>()],
        )?;
        let namespace = PyDict::new(py);
        namespace.set_item("__doc__", ANALYSIS_ERROR_DOC)?;
        namespace.set_item("__module__", "pygranhet._native")?;
        let ty = py
            .get_type::<PyType>()
            .call1(("AnalysisError", bases, namespace))?
            .cast_into::<PyType>()?;
        Ok::<_, PyErr>(ty.unbind())
    })?;
    Ok(ty.bind(py))
}

/// An `AnalysisError` with `message`.
pub fn analysis_error(message: String) -> PyErr {
    Python::attach(|py| match analysis_error_type(py) {
        Ok(ty) => PyErr::from_type(ty.clone(), message),
        Err(e) => e,
    })
}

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
    m.add("AnalysisError", analysis_error_type(py)?)?;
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
    analysis_error(e.to_string())
}

/// Runs `f`, turning a Rust panic (a bug of granhet, never an expected outcome) into
/// a [`SimulationError`] that `except GranhetError` catches, instead of the
/// `PanicException` (a `BaseException`) that would escape it.
pub fn guarded<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        SimulationError::new_err(format!(
            "internal error (a bug of granhet; please report it with the scene): {what}"
        ))
    })
}

/// Panics with `message` inside [`guarded`]: a test hook, so the suite can check
/// that a panic reaches Python as a `SimulationError` (nothing in granhet panics on
/// purpose).
#[pyfunction]
pub fn _panic_for_tests(message: &str) -> PyResult<()> {
    guarded(|| panic!("{message}"))
}

/// Ctrl-Cs (SIGINT) received since the first long call, counted by a handler chained
/// after Python's own (signal-hook-registry calls the previous handler first, so
/// Python still raises `KeyboardInterrupt` in its main thread). Python runs signal
/// handlers only in the main thread, so a run in a worker thread learns of a Ctrl-C
/// only from this count. A handler that Python code installs later with
/// `signal.signal(SIGINT, ...)` replaces both.
static INTERRUPTS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// The count of Ctrl-Cs so far, installing the counter on first use.
pub fn interrupts() -> u64 {
    static INSTALL: std::sync::Once = std::sync::Once::new();
    INSTALL.call_once(|| {
        #[cfg(unix)]
        #[allow(unsafe_code)]
        // SAFETY: the action only increments an atomic, which is async-signal-safe;
        // it allocates, locks and panics nothing.
        let _ = unsafe {
            signal_hook_registry::register(2 /* SIGINT */, || {
                INTERRUPTS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            })
        };
    });
    INTERRUPTS.load(std::sync::atomic::Ordering::Relaxed)
}

/// Python's pending signals (main thread), then a Ctrl-C counted since `since` (any
/// thread): the `KeyboardInterrupt` that stops a long call between two batches.
pub fn check_interrupt(py: Python<'_>, since: u64) -> PyResult<()> {
    py.check_signals()?;
    if interrupts() != since {
        return Err(pyo3::exceptions::PyKeyboardInterrupt::new_err(
            "interrupted (Ctrl-C) while running in a worker thread",
        ));
    }
    Ok(())
}
