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

fn mats<'py>(py: Python<'py>, m: &[[[f64; 2]; 2]]) -> Bound<'py, numpy::PyArray3<f64>> {
    let flat: Vec<f64> = m
        .iter()
        .flat_map(|t| [t[0][0], t[0][1], t[1][0], t[1][1]])
        .collect();
    ndarray::Array3::from_shape_vec((m.len(), 2, 2), flat)
        .expect("n x 2 x 2 elements")
        .into_pyarray(py)
}

/// Best-fit particle strain between a reference and a current configuration over
/// the `n_neighbors` nearest neighbours chosen in the reference (SPEC section 3).
#[pyfunction]
#[pyo3(signature = (reference, current, *, n_neighbors=6, degeneracy_tolerance=1e-10))]
pub fn particle_strain<'py>(
    py: Python<'py>,
    reference: PyReadonlyArray2<'py, f64>,
    current: PyReadonlyArray2<'py, f64>,
    n_neighbors: usize,
    degeneracy_tolerance: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let x0 = rows2("reference", &reference)?;
    let x1 = rows2("current", &current)?;
    let params = hetero_analysis::StrainParams {
        degeneracy_tolerance,
    };
    let s = py
        .detach(|| {
            let nb = hetero_analysis::k_nearest(&x0, n_neighbors)?;
            hetero_analysis::particle_strain(&x0, &x1, &nb, &params)
        })
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    d.set_item("deformation_gradient", mats(py, &s.deformation_gradient))?;
    d.set_item("small_strain", mats(py, &s.small_strain))?;
    d.set_item("green_lagrange", mats(py, &s.green_lagrange))?;
    d.set_item("rotation", s.rotation.into_pyarray(py))?;
    d.set_item("volumetric", s.volumetric.into_pyarray(py))?;
    d.set_item("max_shear", s.max_shear.into_pyarray(py))?;
    d.set_item("d2min", s.d2min.into_pyarray(py))?;
    d.set_item("degenerate", s.degenerate.into_pyarray(py))?;
    Ok(d)
}

fn peak_dict<'py>(py: Python<'py>, p: &hetero_analysis::Peak) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("index", p.index)?;
    d.set_item("strain", p.strain)?;
    d.set_item("stress", p.stress)?;
    d.set_item("prominence", p.prominence)?;
    Ok(d)
}

/// The first and the global peak of a stress–strain curve (SPEC section 5).
#[pyfunction]
#[pyo3(signature = (strain, q, *, smoothing_window=1, prominence_fraction=0.02))]
pub fn find_peaks<'py>(
    py: Python<'py>,
    strain: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray1<'py, f64>,
    smoothing_window: usize,
    prominence_fraction: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let params = hetero_analysis::PeakParams {
        smoothing_window,
        prominence_fraction,
    };
    let (e, s) = (strain.as_array().to_vec(), q.as_array().to_vec());
    let p = hetero_analysis::find_peaks(&e, &s, &params).map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    match &p.first {
        Some(f) => d.set_item("first", peak_dict(py, f)?)?,
        None => d.set_item("first", py.None())?,
    }
    d.set_item("global", peak_dict(py, &p.global)?)?;
    d.set_item("min_prominence", p.min_prominence)?;
    Ok(d)
}

/// Least-squares line `y = a + b x` with R² and standard errors.
#[pyfunction]
pub fn linear_fit<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    y: PyReadonlyArray1<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let (xv, yv) = (x.as_array().to_vec(), y.as_array().to_vec());
    let f = hetero_analysis::linear_fit(&xv, &yv).map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    d.set_item("intercept", f.intercept)?;
    d.set_item("slope", f.slope)?;
    d.set_item("r_squared", f.r_squared)?;
    d.set_item("intercept_se", f.intercept_se)?;
    d.set_item("slope_se", f.slope_se)?;
    d.set_item("n", f.n)?;
    Ok(d)
}
