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
