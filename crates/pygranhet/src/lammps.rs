//! LAMMPS files through `dem_core::io::lammps`: dumps read, data files written. Every
//! error of the files is a `FileError` naming the file (and the line).

use std::path::Path;

use dem_core::io::lammps::{DataFile, Density, read_dump};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{rows2, to_array2};
use crate::errors::FileError;

/// Reads every frame of a LAMMPS `dump custom` file: per frame a dict with
/// `timestep`, `time` (or None), `box` (3 x 2: lo, hi per axis), `boundary`,
/// `ids`, `radii`, `positions`, `velocities` and `forces` (or None) and `columns`
/// (the other columns by name), atoms sorted by id.
#[pyfunction]
pub fn read_lammps_dump<'py>(py: Python<'py>, path: &str) -> PyResult<Bound<'py, PyList>> {
    let frames = py
        .detach(|| read_dump(Path::new(path)))
        .map_err(|e| FileError::new_err(e.to_string()))?;
    let out = PyList::empty(py);
    for f in frames {
        let d = PyDict::new(py);
        d.set_item("timestep", f.timestep)?;
        d.set_item("time", f.time)?;
        let bounds: Vec<f64> = f.bounds.into_iter().flatten().collect();
        d.set_item(
            "box",
            ndarray::Array2::from_shape_vec((3, 2), bounds)
                .expect("3 x 2 bounds")
                .into_pyarray(py),
        )?;
        d.set_item("boundary", f.boundary)?;
        let ids: Vec<i64> = f
            .ids
            .iter()
            .map(|&i| {
                i64::try_from(i).map_err(|_| {
                    FileError::new_err(format!("{path}: atom id {i} does not fit in int64"))
                })
            })
            .collect::<PyResult<_>>()?;
        d.set_item("ids", ids.into_pyarray(py))?;
        d.set_item("radii", f.radii.into_pyarray(py))?;
        d.set_item("positions", to_array2(py, f.positions))?;
        d.set_item("velocities", f.velocities.map(|v| to_array2(py, v)))?;
        d.set_item("forces", f.forces.map(|v| to_array2(py, v)))?;
        let cols = PyDict::new(py);
        for (name, values) in f.columns {
            cols.set_item(name, values.into_pyarray(py))?;
        }
        d.set_item("columns", cols)?;
        out.append(d)?;
    }
    Ok(out)
}

/// Writes a LAMMPS data file (`atom_style sphere`, 2D): `box` is `((xlo, xhi), (ylo,
/// yhi))`, `density` one value per atom (the data file's density column).
#[pyfunction]
#[pyo3(signature = (path, positions, radii, box_, density, *, velocities=None, spins=None, title="granhet packing"))]
#[allow(clippy::too_many_arguments)]
pub fn write_lammps_data<'py>(
    py: Python<'py>,
    path: &str,
    positions: PyReadonlyArray2<'py, f64>,
    radii: PyReadonlyArray1<'py, f64>,
    box_: ((f64, f64), (f64, f64)),
    density: PyReadonlyArray1<'py, f64>,
    velocities: Option<PyReadonlyArray2<'py, f64>>,
    spins: Option<PyReadonlyArray1<'py, f64>>,
    title: &str,
) -> PyResult<()> {
    let positions = rows2("positions", &positions)?;
    let radii = radii.as_array().to_vec();
    let density = density.as_array().to_vec();
    let velocities = velocities.map(|v| rows2("velocities", &v)).transpose()?;
    let spins = spins.map(|w| w.as_array().to_vec());
    let ((x0, x1), (y0, y1)) = box_;
    let data = DataFile {
        title,
        positions: &positions,
        radii: &radii,
        density: Density::PerAtom(&density),
        bounds: [[x0, x1], [y0, y1]],
        velocities: velocities.as_deref(),
        spins: spins.as_deref(),
    };
    py.detach(|| data.write(Path::new(path)))
        .map_err(|e| FileError::new_err(e.to_string()))
}

/// Adds the functions of this file to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(read_lammps_dump, m)?)?;
    m.add_function(wrap_pyfunction!(write_lammps_data, m)?)?;
    Ok(())
}
