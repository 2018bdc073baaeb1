//! Run files of the `granhet` command read through the engine's own HDF5 code.

use std::path::Path;

use numpy::IntoPyArray;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::to_array2;
use crate::errors::FileError;

/// Reads a run file (complete or `.part`): scene, seed, status, time series by
/// column, snapshots, checkpoint steps.
#[pyfunction]
pub fn read_run<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyDict>> {
    let p = Path::new(path);
    let run = py
        .detach(|| dem_core::io::RunFile::read(p))
        .map_err(|e| FileError::new_err(e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("scene", run.scene)?;
    d.set_item("seed", run.seed)?;
    d.set_item("status", run.status)?;
    let ts = PyDict::new(py);
    for (name, values) in run.timeseries {
        ts.set_item(name, values.into_pyarray(py))?;
    }
    d.set_item("timeseries", ts)?;
    let snaps = PyList::empty(py);
    for s in run.snapshots {
        let sd = PyDict::new(py);
        sd.set_item("name", s.name)?;
        sd.set_item("label", s.label)?;
        sd.set_item("step", s.step)?;
        sd.set_item("time", s.time)?;
        sd.set_item("phase", s.phase)?;
        sd.set_item("axial_strain", s.axial_strain)?;
        sd.set_item("positions", to_array2(py, s.positions))?;
        sd.set_item("radii", s.radii.into_pyarray(py))?;
        sd.set_item("contacts", s.contacts)?;
        snaps.append(sd)?;
    }
    d.set_item("snapshots", snaps)?;
    d.set_item("checkpoint_steps", run.checkpoint_steps.into_pyarray(py))?;
    Ok(d)
}

/// Reads the snapshot group `name` (as listed by [`read_run`]) of a run file:
/// `velocities`, `spins`, `walls` (`point`, `normal`, `force`, `stress`) and
/// `contacts` with the keys of `Simulation.contacts()`.
#[pyfunction]
pub fn read_snapshot<'py>(py: Python<'py>, path: &str, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let p = Path::new(path);
    let a = py
        .detach(|| dem_core::io::SnapshotDetail::read(p, name))
        .map_err(|e| FileError::new_err(format!("{path}: snapshot {name:?}: {e}")))?;
    let d = PyDict::new(py);
    d.set_item("velocities", to_array2(py, a.velocities))?;
    d.set_item("spins", a.spins.into_pyarray(py))?;
    let w = PyDict::new(py);
    w.set_item("point", to_array2(py, a.wall_points))?;
    w.set_item("normal", to_array2(py, a.wall_normals))?;
    w.set_item("force", to_array2(py, a.wall_forces))?;
    w.set_item("stress", a.wall_stress.into_pyarray(py))?;
    d.set_item("walls", w)?;
    let c = PyDict::new(py);
    let n = a.pairs.len();
    c.set_item(
        "pairs",
        ndarray::Array2::from_shape_vec((n, 2), a.pairs.into_iter().flatten().collect())
            .expect("n x 2 elements")
            .into_pyarray(py),
    )?;
    c.set_item("points", to_array2(py, a.points))?;
    c.set_item("forces", to_array2(py, a.forces))?;
    c.set_item("normal_force", a.normal_force.into_pyarray(py))?;
    c.set_item("overlap", a.overlap.into_pyarray(py))?;
    let m = a.images.len();
    c.set_item(
        "images",
        ndarray::Array2::from_shape_vec((m, 2), a.images.into_iter().flatten().collect())
            .expect("m x 2 elements")
            .into_pyarray(py),
    )?;
    c.set_item("wall_particles", a.wall_particles.into_pyarray(py))?;
    c.set_item("wall_index", a.wall_index.into_pyarray(py))?;
    c.set_item("wall_points", to_array2(py, a.wall_contact_points))?;
    c.set_item("wall_forces", to_array2(py, a.wall_contact_forces))?;
    d.set_item("contacts", c)?;
    Ok(d)
}
