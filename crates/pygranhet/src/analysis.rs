//! Analysis functions of hetero-analysis over NumPy arrays. Inputs are read-only
//! float64 views converted once; outputs are new arrays owning Rust buffers. The
//! computation runs with the GIL released.

use hetero_analysis::{Boundary, HeterogeneityParams};
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::errors::analysis_to_py;

fn rows2(name: &str, a: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<[f64; 2]>> {
    let v = a.as_array();
    if v.ncols() != 2 {
        return Err(PyValueError::new_err(format!(
            "`{name}` must have shape (N, 2), got {:?}",
            v.shape()
        )));
    }
    Ok(v.rows().into_iter().map(|r| [r[0], r[1]]).collect())
}

/// Per-particle radial and circumferential heterogeneous degrees (SPEC section 1).
/// `box_` is `((xmin, ymin), (xmax, ymax))` of the walls, or None for no walls.
#[pyfunction]
#[pyo3(signature = (positions, radii, *, n_neighbors=6, margin_diameters=2.0, box_=None))]
pub fn heterogeneity<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    radii: PyReadonlyArray1<'py, f64>,
    n_neighbors: usize,
    margin_diameters: f64,
    box_: Option<((f64, f64), (f64, f64))>,
) -> PyResult<Bound<'py, PyDict>> {
    let pos = rows2("positions", &positions)?;
    let rad = radii.as_array().to_vec();
    let boundary = match box_ {
        Some(((x0, y0), (x1, y1))) => Boundary::Box {
            min: [x0, y0],
            max: [x1, y1],
        },
        None => Boundary::None,
    };
    let params = HeterogeneityParams {
        n_neighbors,
        margin_diameters,
    };
    let h = py
        .detach(|| hetero_analysis::heterogeneity(&pos, &rad, &boundary, &params))
        .map_err(analysis_to_py)?;
    let included: Vec<bool> = (0..pos.len()).map(|i| h.included(i)).collect();
    let d = PyDict::new(py);
    d.set_item("h_r", h.h_r.into_pyarray(py))?;
    d.set_item("h_t", h.h_t.into_pyarray(py))?;
    d.set_item("near_boundary", h.near_boundary.into_pyarray(py))?;
    d.set_item("included", included.into_pyarray(py))?;
    d.set_item("margin", h.margin)?;
    d.set_item("mean_h_r", h.mean_h_r)?;
    d.set_item("mean_h_t", h.mean_h_t)?;
    d.set_item("n_included", h.n_included)?;
    Ok(d)
}
