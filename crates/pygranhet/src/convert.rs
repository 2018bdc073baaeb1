//! Conversions between NumPy arrays and the `[f64; 2]` rows of the Rust crates, in
//! one place: shapes are checked once, with the argument's name in the error.

use ndarray::Array2;
use numpy::{IntoPyArray, PyArray2, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// Rows of an `(N, 2)` float64 array; another shape is a `ValueError` naming `name`.
pub fn rows2(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 2]>> {
    let v = a.as_array();
    if v.ncols() != 2 {
        return Err(PyValueError::new_err(format!(
            "`{name}` must have shape (N, 2), got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// An `(N, 2)` NumPy array that owns the buffer made from `v`.
pub fn to_array2<'py>(py: Python<'py>, v: Vec<[f64; 2]>) -> Bound<'py, PyArray2<f64>> {
    let n = v.len();
    let flat: Vec<f64> = v.into_iter().flatten().collect();
    Array2::from_shape_vec((n, 2), flat)
        .expect("n x 2 elements")
        .into_pyarray(py)
}

/// A periodic box as Python passes and receives it: `(x interval or None, y interval or
/// None)`, each interval `(lo, hi)` in m (`Simulation.periodic`, the analyses' `periodic=`).
pub type PyPeriodic = (Option<(f64, f64)>, Option<(f64, f64)>);
