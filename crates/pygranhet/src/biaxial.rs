//! The biaxial experiment of the `granhet` command, run from Python into its HDF5
//! file: the GIL is released while Rust works and taken back every `every` steps
//! to report progress and to notice Ctrl-C, which stops the run after a checkpoint.

use std::ops::ControlFlow;
use std::path::Path;

use dem_core::io::{self, IoError};
use dem_core::protocol::{Accuracy, BOTTOM, BiaxialConfig, LEFT, Phase, RIGHT, TOP, take_given};
use numpy::{PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::{FileError, SceneError, SimulationError, check_interrupt, guarded, interrupts};

pub(crate) fn io_to_py(e: IoError) -> PyErr {
    let msg = e.to_string();
    match e {
        // The engine's message names the command-line flag; in Python it is an argument.
        IoError::Exists { path } => FileError::new_err(format!(
            "{path} exists; refusing to overwrite it (pass force=True)"
        )),
        IoError::Scene { .. } => SceneError::new_err(msg),
        // A parameter the protocol refuses (a scene that cannot make its specimen) is
        // the scene's error; what happens while running is the simulation's.
        IoError::Protocol(dem_core::protocol::ProtocolError::InvalidParameter { .. }) => {
            SceneError::new_err(msg)
        }
        IoError::Protocol(_) => SimulationError::new_err(msg),
        _ => FileError::new_err(msg),
    }
}

/// Runs the paper's biaxial test (or the TOML `scene`) into `output`, with the
/// accuracy preset `accuracy` when given (it replaces the scene's; keys the scene
/// gives explicitly still win), then the `KEY=VALUE` scene keys of `overrides`; calls `progress(step, phase, axial_strain, q)` every
/// `every` steps. Returns the run's
/// summary. Ctrl-C (or an exception raised by `progress`) stops the run after a
/// checkpoint; the exception is re-raised and the `.part` file can be resumed.
///
/// `specimen`, when given, is the caller's packing `(positions (N, 2), radii (N,),
/// box)` with `box` `((xmin, ymin), (xmax, ymax))` or None for the disks' bounding
/// box: the specimen kind `given` instead of the scene's generation (see
/// `dem_core::protocol::take_given`); a bad packing raises `SceneError` naming it.
#[pyfunction]
#[pyo3(signature = (output, *, scene=None, seed=None, rate=None, accuracy=None, overrides=None, force=false, progress=None, every=1000, specimen=None))]
#[allow(clippy::too_many_arguments)]
pub fn run_biaxial<'py>(
    py: Python<'py>,
    output: &str,
    scene: Option<&str>,
    seed: Option<u64>,
    rate: Option<f64>,
    accuracy: Option<&str>,
    overrides: Option<Vec<String>>,
    force: bool,
    progress: Option<Py<PyAny>>,
    every: u64,
    specimen: Option<GivenArgs<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mut cfg = config(scene, seed, rate, accuracy, overrides)?;
    let placed = match specimen {
        None => None,
        Some((positions, radii, bounds)) => {
            let positions = crate::convert::rows2("specimen positions", &positions)?;
            let radii = radii.as_array().to_vec();
            let bounds = bounds.map(|((x0, y0), (x1, y1))| [[x0, y0], [x1, y1]]);
            let limit = dem_core::scene::Limits::default().max_overlap_ratio;
            let p = take_given(&mut cfg.specimen, &positions, &radii, bounds, limit)
                .map_err(|e| SceneError::new_err(format!("specimen: {e}")))?;
            cfg.validate()
                .map_err(|e| SceneError::new_err(format!("specimen: {e}")))?;
            Some(p)
        }
    };
    for w in cfg.warnings() {
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyUserWarning>(),
            &std::ffi::CString::new(w).unwrap_or_default(),
            1,
        )?;
    }
    let path = Path::new(output);
    // Placement of a large specimen takes a while: without the GIL, so other Python
    // threads run; a Ctrl-C meanwhile is noticed at the first progress check.
    let (b, w) = guarded(|| {
        py.detach(|| match placed {
            Some(p) => io::start_given(cfg, p, path, force),
            None => io::start(cfg, path, force),
        })
    })?
    .map_err(io_to_py)?;
    drive(py, b, w, progress, every)
}

/// A packing from Python: positions, radii and an optional box.
type GivenArgs<'py> = (
    PyReadonlyArray2<'py, f64>,
    PyReadonlyArray1<'py, f64>,
    Option<((f64, f64), (f64, f64))>,
);

/// The configuration of a run: `scene` (TOML text) or the preset, the accuracy
/// preset, the `KEY=VALUE` overrides, the seed and the shearing rate.
fn config(
    scene: Option<&str>,
    seed: Option<u64>,
    rate: Option<f64>,
    accuracy: Option<&str>,
    overrides: Option<Vec<String>>,
) -> PyResult<BiaxialConfig> {
    let accuracy = accuracy
        .map(|a| {
            a.parse::<Accuracy>().map_err(|e| {
                pyo3::exceptions::PyValueError::new_err(format!(
                    "`accuracy` must be one of {}, got {:?}",
                    Accuracy::ALL.map(Accuracy::name).join(", "),
                    e.name
                ))
            })
        })
        .transpose()?;
    let mut cfg = match (scene, accuracy) {
        (Some(text), None) => io::parse_scene(text, "scene").map_err(io_to_py)?,
        (Some(text), Some(a)) => {
            // The scene as written first, for its errors' keys and lines.
            io::parse_scene(text, "scene").map_err(io_to_py)?;
            let cfg = BiaxialConfig::from_scene_with_accuracy(text, a)
                .map_err(|e| SceneError::new_err(format!("scene: {}", e.message())))?;
            cfg.validate()
                .map_err(|e| SceneError::new_err(format!("scene: {e}")))?;
            cfg
        }
        (None, Some(a)) => BiaxialConfig::with_accuracy(a),
        (None, None) => BiaxialConfig::default(),
    };
    if let Some(sets) = overrides {
        cfg = io::apply_sets(cfg, &sets).map_err(io_to_py)?;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    if let Some(r) = rate {
        cfg.test.strain_rate = Some(r);
    }
    Ok(cfg)
}

/// The full configuration a run of these arguments would have, as the TOML text its
/// file stores (every key, defaults and preset filled in), checked as a run checks
/// it: a bad key or value raises `SceneError` naming it. Nothing is run or written.
#[pyfunction]
#[pyo3(signature = (*, scene=None, seed=None, rate=None, accuracy=None, overrides=None))]
pub fn resolve_scene(
    scene: Option<&str>,
    seed: Option<u64>,
    rate: Option<f64>,
    accuracy: Option<&str>,
    overrides: Option<Vec<String>>,
) -> PyResult<String> {
    let cfg = config(scene, seed, rate, accuracy, overrides)?;
    cfg.validate()
        .map_err(|e| SceneError::new_err(format!("scene: {e}")))?;
    Ok(io::scene_to_toml(&cfg))
}

/// The specimen of a biaxial scene made by its own generation, without a run file:
/// `until = "generated"` stops when the generation ends (placement, expansion and
/// low-friction cycling to equilibrium, before any servo acts), `"consolidated"` at the
/// start of shearing (isotropically consolidated to the confining stress and
/// re-equilibrated at the test friction). Returns the positions and radii by id, the
/// walls' box, the step and the phase reached. Ctrl-C stops it (KeyboardInterrupt).
#[pyfunction]
#[pyo3(signature = (*, scene=None, seed=None, accuracy=None, overrides=None, until="generated"))]
pub fn generate_specimen<'py>(
    py: Python<'py>,
    scene: Option<&str>,
    seed: Option<u64>,
    accuracy: Option<&str>,
    overrides: Option<Vec<String>>,
    until: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let stop = match until {
        "generated" => Phase::Consolidate,
        "consolidated" => Phase::Shear,
        other => {
            return Err(pyo3::exceptions::PyValueError::new_err(format!(
                "`until` must be \"generated\" or \"consolidated\", got {other:?}"
            )));
        }
    };
    let cfg = config(scene, seed, None, accuracy, overrides)?;
    let mut b = guarded(|| py.detach(|| dem_core::protocol::Biaxial::new(cfg)))?
        .map_err(|e| SimulationError::new_err(e.to_string()))?;
    let since = interrupts();
    loop {
        // A thousand steps at a time without the GIL, then a look for Ctrl-C.
        let reached = guarded(|| {
            // On a thread of rayon's pool, as a run is (see `drive`).
            py.detach(|| {
                rayon::scope(|_| {
                    for _ in 0..1000 {
                        if b.phase().code() >= stop.code() {
                            return Ok(true);
                        }
                        b.advance()?;
                    }
                    Ok::<bool, dem_core::protocol::ProtocolError>(b.phase().code() >= stop.code())
                })
            })
        })?
        .map_err(|e| SimulationError::new_err(e.to_string()))?;
        if reached {
            break;
        }
        check_interrupt(py, since)?;
    }
    let sim = b.simulation();
    let walls = sim.walls();
    let (x0, x1) = (walls[LEFT].point[0], walls[RIGHT].point[0]);
    let (y0, y1) = (walls[BOTTOM].point[1], walls[TOP].point[1]);
    let d = PyDict::new(py);
    d.set_item("positions", crate::convert::to_array2(py, sim.positions()))?;
    d.set_item("radii", numpy::IntoPyArray::into_pyarray(sim.radii(), py))?;
    d.set_item("box", ((x0, y0), (x1, y1)))?;
    d.set_item("step", sim.step_count())?;
    d.set_item("phase", b.phase().name())?;
    Ok(d)
}

/// Resumes the interrupted run `path` (its `.h5.part`, or the final name) from its
/// last checkpoint and drives it to the end, as `granhet resume` does, bit for bit
/// the run that was not interrupted; `progress` and `every` as in [`run_biaxial`].
/// Returns the run's summary.
#[pyfunction]
#[pyo3(signature = (path, *, progress=None, every=1000))]
pub fn resume_biaxial<'py>(
    py: Python<'py>,
    path: &str,
    progress: Option<Py<PyAny>>,
    every: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let path = Path::new(path);
    let (b, w) = guarded(|| py.detach(|| io::reopen(path)))?.map_err(io_to_py)?;
    drive(py, b, w, progress, every)
}

/// Drives a started or reopened run to the end, reporting progress every `every`
/// steps and stopping after a checkpoint on Ctrl-C or an exception of `progress`.
fn drive<'py>(
    py: Python<'py>,
    b: dem_core::protocol::Biaxial,
    w: io::RunWriter,
    progress: Option<Py<PyAny>>,
    every: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let every = every.max(1);
    let since = interrupts();
    let mut raised: Option<PyErr> = None;
    let mut late: Option<PyErr> = None;
    let result = guarded(|| {
        // The whole run on a thread of rayon's pool: each step's parallel passes are
        // then joined by work stealing, not handed to the pool from outside and waited
        // for (which, with a one-thread pool beside an idle core, made a 361-disk run
        // from Python 2.8 times slower than the same run beside a busy one).
        py.detach(|| {
            rayon::scope(|_| {
                io::drive(b, w, |b, _tick| {
                    let step = b.simulation().step_count();
                    if b.is_done() {
                        // The run is complete and renamed: what the callable raises now
                        // cannot stop it, and must not hide it.
                        if let Some(cb) = &progress {
                            Python::attach(|py| {
                                let args = (step, b.phase().name(), b.axial_strain(), b.deviator());
                                if let Err(e) = cb.call1(py, args) {
                                    late = Some(e);
                                }
                            });
                        }
                        return ControlFlow::Continue(());
                    }
                    if !step.is_multiple_of(every) {
                        return ControlFlow::Continue(());
                    }
                    Python::attach(|py| {
                        if let Some(cb) = &progress {
                            let q = if b.phase() == Phase::Shear {
                                b.deviator()
                            } else {
                                f64::NAN
                            };
                            let args = (step, b.phase().name(), b.axial_strain(), q);
                            if let Err(e) = cb.call1(py, args) {
                                raised = Some(e);
                                return ControlFlow::Break(());
                            }
                        }
                        match check_interrupt(py, since) {
                            Ok(()) => ControlFlow::Continue(()),
                            Err(e) => {
                                raised = Some(e);
                                ControlFlow::Break(())
                            }
                        }
                    })
                })
            })
        })
    })?;
    if let Some(e) = raised {
        return Err(e);
    }
    let s = result.map_err(io_to_py)?;
    if let Some(e) = late {
        let msg = format!(
            "the progress callable raised after the run completed ({e}); the run is complete in {}",
            s.path.display()
        );
        PyErr::warn(
            py,
            &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(),
            &std::ffi::CString::new(msg).unwrap_or_default(),
            1,
        )?;
    }
    let d = PyDict::new(py);
    d.set_item("path", s.path.display().to_string())?;
    d.set_item("sidecar", s.sidecar.display().to_string())?;
    d.set_item("steps", s.steps)?;
    d.set_item("particles", s.particles)?;
    d.set_item("peak_q", s.peak_q)?;
    d.set_item("peak_strain", s.peak_strain)?;
    d.set_item("final_volumetric_strain", s.final_volumetric_strain)?;
    d.set_item("final_axial_strain", s.final_axial_strain)?;
    d.set_item("wall_interior_gap", s.wall_interior_gap)?;
    d.set_item("overlap_mean", s.overlap[0])?;
    d.set_item("overlap_max", s.overlap[1])?;
    Ok(d)
}
