//! Analysis functions of hetero-analysis over NumPy arrays. Inputs are read-only
//! float64 views converted once; outputs are new arrays owning Rust buffers. The
//! computation runs with the GIL released.

use hetero_analysis::{Boundary, Contacts, HeterogeneityParams, PeriodicBox};
use ndarray::Array2;
use numpy::{IntoPyArray, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{PyPeriodic, rows2};
use crate::errors::{analysis_error, analysis_to_py};

/// The box of `periodic` (no periodic axis for None), checked; errors name `argument`.
fn periodic_box(argument: &str, periodic: Option<PyPeriodic>) -> PyResult<PeriodicBox> {
    let Some((x, y)) = periodic else {
        return Ok(PeriodicBox::default());
    };
    let b = PeriodicBox {
        x: x.map(|(lo, hi)| [lo, hi]),
        y: y.map(|(lo, hi)| [lo, hi]),
    };
    b.validate().map_err(|e| match e {
        hetero_analysis::AnalysisError::InvalidParameter { reason, .. } => {
            analysis_error(format!("`{argument}` is invalid: {reason}"))
        }
        other => analysis_to_py(other),
    })?;
    Ok(b)
}

/// The walls of `box_` = `((xmin, ymin), (xmax, ymax))`, or none.
fn walls_box(box_: Option<((f64, f64), (f64, f64))>) -> Boundary {
    match box_ {
        Some(((x0, y0), (x1, y1))) => Boundary::Box {
            min: [x0, y0],
            max: [x1, y1],
        },
        None => Boundary::None,
    }
}

/// Per-particle radial and circumferential heterogeneous degrees (SPEC section 1).
/// `box_` is `((xmin, ymin), (xmax, ymax))` of the walls, or None for no walls;
/// `periodic` the periodic sides (shells then reach across them).
#[pyfunction]
#[pyo3(signature = (positions, radii, *, n_neighbors=6, margin_diameters=2.0, box_=None, periodic=None))]
pub fn heterogeneity<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    radii: PyReadonlyArray1<'py, f64>,
    n_neighbors: usize,
    margin_diameters: f64,
    box_: Option<((f64, f64), (f64, f64))>,
    periodic: Option<PyPeriodic>,
) -> PyResult<Bound<'py, PyDict>> {
    let periodic = periodic_box("periodic", periodic)?;
    let pos = rows2("positions", &positions)?;
    let rad = radii.as_array().to_vec();
    let boundary = walls_box(box_);
    let params = HeterogeneityParams {
        n_neighbors,
        margin_diameters,
    };
    let h = py
        .detach(|| {
            hetero_analysis::heterogeneity_periodic(&pos, &rad, &boundary, &params, &periodic)
        })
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
/// the `n_neighbors` nearest neighbours chosen in the reference (SPEC section 3). With
/// `periodic` (the reference's periodic sides; `current_periodic` the current's,
/// default the same) neighbours and branch vectors are nearest images.
#[pyfunction]
#[pyo3(signature = (reference, current, *, n_neighbors=6, degeneracy_tolerance=1e-10, periodic=None, current_periodic=None))]
pub fn particle_strain<'py>(
    py: Python<'py>,
    reference: PyReadonlyArray2<'py, f64>,
    current: PyReadonlyArray2<'py, f64>,
    n_neighbors: usize,
    degeneracy_tolerance: f64,
    periodic: Option<PyPeriodic>,
    current_periodic: Option<PyPeriodic>,
) -> PyResult<Bound<'py, PyDict>> {
    let x0 = rows2("reference", &reference)?;
    let x1 = rows2("current", &current)?;
    let ref_box = periodic_box("periodic", periodic)?;
    let cur_box = match current_periodic {
        Some(c) => periodic_box("current_periodic", Some(c))?,
        None => ref_box,
    };
    let params = hetero_analysis::StrainParams {
        degeneracy_tolerance,
    };
    let s = py
        .detach(|| {
            hetero_analysis::StrainParams::validate_n_neighbors(n_neighbors)?;
            let nb = hetero_analysis::k_nearest_periodic(&x0, n_neighbors, &ref_box)?;
            hetero_analysis::particle_strain_periodic(&x0, &x1, &nb, &params, &ref_box, &cur_box)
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
    d.set_item("drop", p.drop)?;
    Ok(d)
}

fn marker_item<'py>(
    py: Python<'py>,
    m: &Option<hetero_analysis::Marker>,
) -> PyResult<Bound<'py, PyAny>> {
    match m {
        None => Ok(py.None().into_bound(py)),
        Some(m) => {
            let d = PyDict::new(py);
            d.set_item("index", m.index)?;
            d.set_item("strain", m.strain)?;
            d.set_item("value", m.value)?;
            Ok(d.into_any())
        }
    }
}

/// The first and the global peak of a stress–strain curve with the markers beside them:
/// onset of dilatancy and maximum dilatancy rate from `volumetric` (compression
/// positive), the jump of the `sliding` fraction (SPEC section 5).
#[pyfunction]
#[pyo3(signature = (
    strain, q, *, volumetric=None, sliding=None, smoothing_window=1, prominence_fraction=0.02,
    min_prominence=None, min_rows_before=10, marker_window=5
))]
#[allow(clippy::too_many_arguments)]
pub fn find_peaks<'py>(
    py: Python<'py>,
    strain: PyReadonlyArray1<'py, f64>,
    q: PyReadonlyArray1<'py, f64>,
    volumetric: Option<PyReadonlyArray1<'py, f64>>,
    sliding: Option<PyReadonlyArray1<'py, f64>>,
    smoothing_window: usize,
    prominence_fraction: f64,
    min_prominence: Option<f64>,
    min_rows_before: usize,
    marker_window: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let params = hetero_analysis::PeakParams {
        smoothing_window,
        prominence_fraction,
        min_prominence,
        min_rows_before,
        marker_window,
    };
    let (e, s) = (strain.as_array().to_vec(), q.as_array().to_vec());
    let v = volumetric.map(|a| a.as_array().to_vec());
    let f = sliding.map(|a| a.as_array().to_vec());
    let r = py
        .detach(|| hetero_analysis::peak_report(&e, &s, v.as_deref(), f.as_deref(), &params))
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    match &r.first {
        Some(f) => d.set_item("first", peak_dict(py, f)?)?,
        None => d.set_item("first", py.None())?,
    }
    d.set_item("global", peak_dict(py, &r.global)?)?;
    d.set_item("threshold", r.threshold)?;
    d.set_item(
        "dilatancy_onset",
        marker_item(py, &r.markers.dilatancy_onset)?,
    )?;
    d.set_item(
        "max_dilatancy_rate",
        marker_item(py, &r.markers.max_dilatancy_rate)?,
    )?;
    d.set_item("sliding_jump", marker_item(py, &r.markers.sliding_jump)?)?;
    Ok(d)
}

/// How far replicate curves `q(eps)` lie apart at the same strain: `curves` is a list
/// of `(strain, q)` pairs, possibly on different grids (SPEC section 5).
#[pyfunction]
pub fn replicate_spread<'py>(
    py: Python<'py>,
    curves: Vec<(PyReadonlyArray1<'py, f64>, PyReadonlyArray1<'py, f64>)>,
) -> PyResult<Bound<'py, PyDict>> {
    let owned: Vec<(Vec<f64>, Vec<f64>)> = curves
        .iter()
        .map(|(e, q)| (e.as_array().to_vec(), q.as_array().to_vec()))
        .collect();
    let r = py
        .detach(|| {
            let views: Vec<(&[f64], &[f64])> = owned
                .iter()
                .map(|(e, q)| (e.as_slice(), q.as_slice()))
                .collect();
            hetero_analysis::replicate_spread(&views)
        })
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    d.set_item("strain", r.strain.into_pyarray(py))?;
    d.set_item("spread", r.spread.into_pyarray(py))?;
    d.set_item("max", r.max)?;
    d.set_item("median", r.median)?;
    d.set_item("strain_at_max", r.strain_at_max)?;
    d.set_item("n_replicates", r.n_replicates)?;
    Ok(d)
}

/// Mean, sample standard deviation and count of the replicates' first peaks, given as
/// an `(N, 2)` array of `(strain, stress)` rows (SPEC section 5).
#[pyfunction]
pub fn replicate_peak_stats<'py>(
    py: Python<'py>,
    peaks: PyReadonlyArray2<'py, f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let p = rows2("peaks", &peaks)?;
    let r = hetero_analysis::replicate_peak_stats(&p).map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    d.set_item("n", r.n)?;
    d.set_item("mean_strain", r.mean_strain)?;
    d.set_item("std_strain", r.std_strain)?;
    d.set_item("mean_stress", r.mean_stress)?;
    d.set_item("std_stress", r.std_stress)?;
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

/// Contact arrays as Python passes them, converted and checked once.
struct ContactArrays {
    pairs: Vec<[usize; 2]>,
    points: Vec<[f64; 2]>,
    forces: Vec<[f64; 2]>,
    wall_particles: Vec<usize>,
    wall_points: Vec<[f64; 2]>,
    wall_forces: Vec<[f64; 2]>,
}

fn index(name: &str, k: usize, v: i64) -> PyResult<usize> {
    usize::try_from(v)
        .map_err(|_| PyValueError::new_err(format!("`{name}[{k}]` = {v}: indices must be >= 0")))
}

impl ContactArrays {
    #[allow(clippy::too_many_arguments)]
    fn new(
        pairs: &PyReadonlyArray2<'_, i64>,
        points: &PyReadonlyArray2<'_, f64>,
        forces: &PyReadonlyArray2<'_, f64>,
        wall_particles: &PyReadonlyArray1<'_, i64>,
        wall_points: &PyReadonlyArray2<'_, f64>,
        wall_forces: &PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let pv = pairs.as_array();
        if pv.ncols() != 2 {
            return Err(PyValueError::new_err(format!(
                "`pairs` must have shape (M, 2), got {:?}",
                pv.shape()
            )));
        }
        let mut ps = Vec::with_capacity(pv.nrows());
        for (k, r) in pv.rows().into_iter().enumerate() {
            ps.push([index("pairs", k, r[0])?, index("pairs", k, r[1])?]);
        }
        let wp = wall_particles
            .as_array()
            .iter()
            .enumerate()
            .map(|(k, &v)| index("wall_particles", k, v))
            .collect::<PyResult<Vec<usize>>>()?;
        Ok(ContactArrays {
            pairs: ps,
            points: rows2("points", points)?,
            forces: rows2("forces", forces)?,
            wall_particles: wp,
            wall_points: rows2("wall_points", wall_points)?,
            wall_forces: rows2("wall_forces", wall_forces)?,
        })
    }

    fn view(&self) -> Contacts<'_> {
        Contacts::new(&self.pairs, &self.points, &self.forces).with_walls(
            &self.wall_particles,
            &self.wall_points,
            &self.wall_forces,
        )
    }
}

/// The particle weightings of a region stress by their names.
const WEIGHTINGS: [(&str, hetero_analysis::Weighting); 2] = [
    ("centre", hetero_analysis::Weighting::Centre),
    ("area", hetero_analysis::Weighting::Area),
];

/// The particle weighting of a region stress by its name; another name is an
/// `AnalysisError` naming `weighting`.
fn weighting_of(weighting: &str) -> PyResult<hetero_analysis::Weighting> {
    WEIGHTINGS
        .iter()
        .find(|(name, _)| *name == weighting)
        .map(|&(_, w)| w)
        .ok_or_else(|| {
            analysis_to_py(hetero_analysis::AnalysisError::InvalidParameter {
                argument: "weighting",
                reason: format!("must be \"centre\" or \"area\", got {weighting:?}"),
            })
        })
}

/// The name of a weighting, as [`weighting_of`] reads it.
fn weighting_name(weighting: hetero_analysis::Weighting) -> &'static str {
    WEIGHTINGS
        .iter()
        .find(|(_, w)| *w == weighting)
        .map(|&(name, _)| name)
        .expect("every weighting has a name")
}

/// Love–Weber stress of the particles of a region (wall contacts included), reported
/// compression positive. `rect` is `((xmin, ymin), (xmax, ymax))`; without it every
/// particle counts, over `area` (m^2). `weighting` `"centre"` counts the particles
/// whose centres lie inside, `"area"` the fraction of each disk inside (needs
/// `radii`; the engine's interior stress). With `periodic` the arms are nearest
/// images and the rectangle wraps (centre rule only).
#[pyfunction]
#[pyo3(signature = (positions, pairs, points, forces, wall_particles, wall_points, wall_forces, *, rect=None, area=None, thickness=1.0, periodic=None, radii=None, weighting="centre"))]
#[allow(clippy::too_many_arguments)]
pub fn love_weber_stress<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    pairs: PyReadonlyArray2<'py, i64>,
    points: PyReadonlyArray2<'py, f64>,
    forces: PyReadonlyArray2<'py, f64>,
    wall_particles: PyReadonlyArray1<'py, i64>,
    wall_points: PyReadonlyArray2<'py, f64>,
    wall_forces: PyReadonlyArray2<'py, f64>,
    rect: Option<((f64, f64), (f64, f64))>,
    area: Option<f64>,
    thickness: f64,
    periodic: Option<PyPeriodic>,
    radii: Option<PyReadonlyArray1<'py, f64>>,
    weighting: &str,
) -> PyResult<Bound<'py, PyDict>> {
    let periodic = periodic_box("periodic", periodic)?;
    let pos = rows2("positions", &positions)?;
    let weighting = weighting_of(weighting)?;
    let radii = match (radii, weighting) {
        (Some(r), _) => r.as_array().to_vec(),
        (None, hetero_analysis::Weighting::Centre) => Vec::new(),
        (None, hetero_analysis::Weighting::Area) => {
            return Err(PyValueError::new_err(
                "`weighting=\"area\"` needs the particles' `radii`",
            ));
        }
    };
    let c = ContactArrays::new(
        &pairs,
        &points,
        &forces,
        &wall_particles,
        &wall_points,
        &wall_forces,
    )?;
    let region = match (rect, area) {
        (Some(((x0, y0), (x1, y1))), None) => hetero_analysis::Region::Rect {
            min: [x0, y0],
            max: [x1, y1],
        },
        (None, Some(a)) => hetero_analysis::Region::All { area: a },
        _ => {
            return Err(PyValueError::new_err(
                "give exactly one of `rect` (a region) or `area` (all particles)",
            ));
        }
    };
    let s = hetero_analysis::love_weber_stress_weighted(
        &pos,
        &radii,
        &c.view().with_periodic(periodic),
        &region,
        thickness,
        weighting,
    )
    .map_err(analysis_to_py)?;
    let cp = hetero_analysis::to_compression_positive(s.tensor);
    let d = PyDict::new(py);
    let flat = vec![cp[0][0], cp[0][1], cp[1][0], cp[1][1]];
    d.set_item(
        "tensor",
        Array2::from_shape_vec((2, 2), flat)
            .expect("2 x 2")
            .into_pyarray(py),
    )?;
    d.set_item("antisymmetric", s.antisymmetric)?;
    d.set_item("sigma1", s.principal.sigma1)?;
    d.set_item("sigma3", s.principal.sigma3)?;
    d.set_item("angle1", s.principal.angle1)?;
    d.set_item("p", s.p())?;
    d.set_item("q", s.q())?;
    d.set_item("n_particles", s.n_particles)?;
    Ok(d)
}

/// Force chains after Peters et al. (2005) (SPEC section 4); with `periodic`, chains
/// run across the periodic sides.
#[pyfunction]
#[pyo3(signature = (positions, radii, pairs, points, forces, wall_particles, wall_points, wall_forces, *, max_angle_deg=45.0, min_particles=3, thickness=1.0, periodic=None))]
#[allow(clippy::too_many_arguments)]
pub fn force_chains<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    radii: PyReadonlyArray1<'py, f64>,
    pairs: PyReadonlyArray2<'py, i64>,
    points: PyReadonlyArray2<'py, f64>,
    forces: PyReadonlyArray2<'py, f64>,
    wall_particles: PyReadonlyArray1<'py, i64>,
    wall_points: PyReadonlyArray2<'py, f64>,
    wall_forces: PyReadonlyArray2<'py, f64>,
    max_angle_deg: f64,
    min_particles: usize,
    thickness: f64,
    periodic: Option<PyPeriodic>,
) -> PyResult<Bound<'py, PyDict>> {
    let periodic = periodic_box("periodic", periodic)?;
    let pos = rows2("positions", &positions)?;
    let rad = radii.as_array().to_vec();
    let c = ContactArrays::new(
        &pairs,
        &points,
        &forces,
        &wall_particles,
        &wall_points,
        &wall_forces,
    )?;
    let params = hetero_analysis::ForceChainParams {
        max_angle_deg,
        min_particles,
        thickness,
    };
    let fc = py
        .detach(|| {
            hetero_analysis::force_chains(&pos, &rad, &c.view().with_periodic(periodic), &params)
        })
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    let chains: Vec<Bound<'py, numpy::PyArray1<i64>>> = fc
        .chains
        .iter()
        .map(|ch| {
            ch.particles
                .iter()
                .map(|&p| p as i64)
                .collect::<Vec<i64>>()
                .into_pyarray(py)
        })
        .collect();
    d.set_item("chains", chains)?;
    let lengths: Vec<f64> = fc.chains.iter().map(|ch| ch.length).collect();
    let orient: Vec<f64> = fc.chains.iter().map(|ch| ch.orientation).collect();
    d.set_item("lengths", lengths.into_pyarray(py))?;
    d.set_item("orientations", orient.into_pyarray(py))?;
    let chain_of: Vec<i64> = fc
        .chain_of
        .iter()
        .map(|c| c.map_or(-1, |k| k as i64))
        .collect();
    d.set_item("chain_of", chain_of.into_pyarray(py))?;
    d.set_item("fraction_in_chains", fc.fraction_in_chains)?;
    d.set_item("major_stress", fc.major_stress.into_pyarray(py))?;
    d.set_item("candidate", fc.candidate.into_pyarray(py))?;
    Ok(d)
}

/// The couple-stress volume-average study and its characterization size (SPEC
/// section 6) inside the walls `box_` = `((xmin, ymin), (xmax, ymax))` (None: the
/// particles' extent), across the sides of `periodic`; circles around `centres` (an
/// `(M, 2)` array) or `n_centres` drawn with `seed`.
#[pyfunction]
#[pyo3(signature = (positions, radii, pairs, points, forces, wall_particles, wall_points, wall_forces, box_=None, *, n_radii=50, n_centres=100, threshold=0.05, seed=0, thickness=1.0, periodic=None, centres=None))]
#[allow(clippy::too_many_arguments)]
pub fn couple_stress_size_study<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    radii: PyReadonlyArray1<'py, f64>,
    pairs: PyReadonlyArray2<'py, i64>,
    points: PyReadonlyArray2<'py, f64>,
    forces: PyReadonlyArray2<'py, f64>,
    wall_particles: PyReadonlyArray1<'py, i64>,
    wall_points: PyReadonlyArray2<'py, f64>,
    wall_forces: PyReadonlyArray2<'py, f64>,
    box_: Option<((f64, f64), (f64, f64))>,
    n_radii: usize,
    n_centres: usize,
    threshold: f64,
    seed: u64,
    thickness: f64,
    periodic: Option<PyPeriodic>,
    centres: Option<PyReadonlyArray2<'py, f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let periodic = periodic_box("periodic", periodic)?;
    let centres = centres.map(|c| rows2("centres", &c)).transpose()?;
    let pos = rows2("positions", &positions)?;
    let rad = radii.as_array().to_vec();
    let c = ContactArrays::new(
        &pairs,
        &points,
        &forces,
        &wall_particles,
        &wall_points,
        &wall_forces,
    )?;
    let boundary = walls_box(box_);
    let params = hetero_analysis::SizeStudyParams {
        n_radii,
        n_centres,
        centres,
        threshold,
        seed,
        thickness,
        ..Default::default()
    };
    let st = py
        .detach(|| {
            hetero_analysis::couple_stress_size_study(
                &pos,
                &rad,
                &c.view().with_periodic(periodic),
                &boundary,
                &params,
            )
        })
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    d.set_item(
        "characterization_size_over_d",
        st.characterization_size_over_d(),
    )?;
    d.set_item("radii", st.radii.into_pyarray(py))?;
    d.set_item("j_of_mean", st.j_of_mean.into_pyarray(py))?;
    d.set_item("mean_of_j", st.mean_of_j.into_pyarray(py))?;
    d.set_item("ratio", st.ratio.into_pyarray(py))?;
    d.set_item("characterization_size", st.characterization_size)?;
    d.set_item("threshold", st.threshold)?;
    d.set_item("diameter", st.diameter)?;
    d.set_item("mean_stress", st.mean_stress)?;
    Ok(d)
}

/// The band threshold of at most one of `k_std` (`mean + k_std std`) and `threshold`
/// (a fixed strain), Otsu's split of the distribution when neither is given; checked
/// by `BandThreshold::validate`, its error naming the argument given (the crate calls
/// both numbers `threshold`).
fn band_threshold(
    k_std: Option<f64>,
    threshold: Option<f64>,
) -> PyResult<hetero_analysis::BandThreshold> {
    let (rule, name) = match (threshold, k_std) {
        (Some(_), Some(_)) => {
            return Err(analysis_to_py(
                hetero_analysis::AnalysisError::InvalidParameter {
                    argument: "k_std",
                    reason: "give at most one of `k_std` and `threshold`".into(),
                },
            ));
        }
        (Some(t), None) => (hetero_analysis::BandThreshold::Absolute(t), "threshold"),
        (None, Some(k)) => (hetero_analysis::BandThreshold::MeanPlusStd(k), "k_std"),
        (None, None) => (hetero_analysis::BandThreshold::Otsu, "threshold"),
    };
    rule.validate()
        .map_err(|e| analysis_to_py(e.with_argument(name)))?;
    Ok(rule)
}

fn band_dict<'py>(
    py: Python<'py>,
    positions: &[[f64; 2]],
    band: hetero_analysis::ShearBand,
    modes: hetero_analysis::ModeReport,
    dominant: Option<hetero_analysis::DominantBand>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let mut in_band = vec![false; positions.len()];
    if let Some(b) = &dominant {
        for &i in &b.particles {
            in_band[i] = true;
        }
    }
    d.set_item("mask", band.mask.into_pyarray(py))?;
    d.set_item("threshold", band.threshold)?;
    d.set_item("n_band", band.n_band)?;
    d.set_item("fraction", band.fraction)?;
    d.set_item("inclination", dominant.as_ref().map(|b| b.inclination))?;
    d.set_item("thickness", dominant.as_ref().map(|b| b.thickness))?;
    d.set_item(
        "centroid",
        dominant.as_ref().map(|b| (b.centroid[0], b.centroid[1])),
    )?;
    d.set_item("band", in_band.into_pyarray(py))?;
    d.set_item("mask_inclination", band.inclination)?;
    d.set_item("mask_thickness", band.thickness)?;
    let mode = match modes.mode {
        hetero_analysis::DeformationMode::SingleBand => "single_band",
        hetero_analysis::DeformationMode::CrossingBands => "crossing_bands",
        hetero_analysis::DeformationMode::DiffuseBulging => "diffuse_bulging",
    };
    d.set_item("mode", mode)?;
    d.set_item("orientations", modes.orientations.into_pyarray(py))?;
    Ok(d)
}

/// The shear band of a strain field (SPEC section 3): the mask of particles whose
/// maximum shear exceeds the threshold (Otsu's split of its distribution, or `mean +
/// k_std std`, or the strain `threshold`), the deformation mode of the snapshot, and the band
/// along its strongest orientation (`band`, with its inclination, thickness and
/// centroid; None when diffuse); `mask_inclination` and `mask_thickness` are the
/// principal axis of the whole mask.
#[pyfunction]
#[pyo3(signature = (positions, radii, max_shear, *, k_std=None, threshold=None))]
pub fn shear_band<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    radii: PyReadonlyArray1<'py, f64>,
    max_shear: PyReadonlyArray1<'py, f64>,
    k_std: Option<f64>,
    threshold: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let pos = rows2("positions", &positions)?;
    let rad = radii.as_array().to_vec();
    let shear = max_shear.as_array().to_vec();
    let threshold = band_threshold(k_std, threshold)?;
    let band = py
        .detach(|| {
            let band = hetero_analysis::shear_band(&pos, &shear, None, threshold)?;
            let modes = hetero_analysis::classify_deformation(
                &pos,
                &rad,
                &band.mask,
                &hetero_analysis::ModeParams::default(),
            )?;
            let dominant = hetero_analysis::dominant_band(&pos, &modes);
            Ok::<_, hetero_analysis::AnalysisError>((band, modes, dominant))
        })
        .map_err(analysis_to_py)?;
    band_dict(py, &pos, band.0, band.1, band.2)
}

/// Band generation and growth over a sequence of snapshots (SPEC section 3): for
/// each snapshot `k` the band of `max_shear[k]` over `positions[k]` and `radii[k]`,
/// as [`shear_band`] reports it, through `hetero_analysis::band_evolution`.
#[pyfunction]
#[pyo3(signature = (positions, radii, max_shear, *, k_std=None, threshold=None))]
pub fn band_evolution<'py>(
    py: Python<'py>,
    positions: Vec<PyReadonlyArray2<'py, f64>>,
    radii: Vec<PyReadonlyArray1<'py, f64>>,
    max_shear: Vec<PyReadonlyArray1<'py, f64>>,
    k_std: Option<f64>,
    threshold: Option<f64>,
) -> PyResult<Bound<'py, PyList>> {
    let n = positions.len();
    if radii.len() != n || max_shear.len() != n {
        return Err(PyValueError::new_err(format!(
            "`radii` and `max_shear` must have one entry per snapshot of `positions` ({n}), got {} and {}",
            radii.len(),
            max_shear.len()
        )));
    }
    let pos = positions
        .iter()
        .enumerate()
        .map(|(k, p)| rows2(&format!("positions[{k}]"), p))
        .collect::<PyResult<Vec<_>>>()?;
    let rad: Vec<Vec<f64>> = radii.iter().map(|r| r.as_array().to_vec()).collect();
    let shear: Vec<Vec<f64>> = max_shear.iter().map(|s| s.as_array().to_vec()).collect();
    let threshold = band_threshold(k_std, threshold)?;
    let bands = py
        .detach(|| {
            let snaps: Vec<hetero_analysis::BandSnapshot<'_>> = (0..n)
                .map(|k| hetero_analysis::BandSnapshot {
                    positions: &pos[k],
                    radii: &rad[k],
                    max_shear: &shear[k],
                    include: None,
                })
                .collect();
            hetero_analysis::band_evolution(
                &snaps,
                threshold,
                &hetero_analysis::ModeParams::default(),
            )
        })
        .map_err(analysis_to_py)?;
    let out = PyList::empty(py);
    for (k, b) in bands.into_iter().enumerate() {
        out.append(band_dict(py, &pos[k], b.band, b.mode, b.dominant)?)?;
    }
    Ok(out)
}

/// Correlation of a heterogeneity field with a strain field, per particle and on a
/// grid of `nx` x `ny` cells over `box_` (SPEC section 3).
#[pyfunction]
#[pyo3(signature = (positions, heterogeneity, strain, box_, *, nx=10, ny=15, min_count=3))]
#[allow(clippy::too_many_arguments)]
pub fn consistency<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    heterogeneity: PyReadonlyArray1<'py, f64>,
    strain: PyReadonlyArray1<'py, f64>,
    box_: ((f64, f64), (f64, f64)),
    nx: usize,
    ny: usize,
    min_count: usize,
) -> PyResult<Bound<'py, PyDict>> {
    let pos = rows2("positions", &positions)?;
    let (h, e) = (
        heterogeneity.as_array().to_vec(),
        strain.as_array().to_vec(),
    );
    let ((x0, y0), (x1, y1)) = box_;
    let grid = hetero_analysis::CellGrid {
        min: [x0, y0],
        max: [x1, y1],
        nx,
        ny,
        min_count,
    };
    let c = hetero_analysis::heterogeneity_strain_consistency(&pos, &h, &e, None, &grid)
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    d.set_item("pearson", c.per_particle.pearson)?;
    d.set_item("spearman", c.per_particle.spearman)?;
    d.set_item("n", c.per_particle.n)?;
    d.set_item("coarse_pearson", c.coarse.pearson)?;
    d.set_item("coarse_spearman", c.coarse.spearman)?;
    d.set_item("coarse_n", c.coarse.n)?;
    Ok(d)
}

/// The packing's covariates of the heterogeneity study (SPEC section 9): hexatic
/// order of the `n_neighbors` shell (particles within `margin_diameters` of the walls
/// of `box_` left out of its means), mechanical coordination, overlaps / d and the
/// porosity of `box_` = `((xmin, ymin), (xmax, ymax))` (None: no walls, NaN porosity,
/// wall contacts counted in the coordination only), across the sides of `periodic`.
#[pyfunction]
#[pyo3(signature = (positions, radii, pairs, points, forces, wall_particles, wall_points, wall_forces, box_=None, *, n_neighbors=6, margin_diameters=2.0, periodic=None))]
#[allow(clippy::too_many_arguments)]
pub fn packing_structure<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    radii: PyReadonlyArray1<'py, f64>,
    pairs: PyReadonlyArray2<'py, i64>,
    points: PyReadonlyArray2<'py, f64>,
    forces: PyReadonlyArray2<'py, f64>,
    wall_particles: PyReadonlyArray1<'py, i64>,
    wall_points: PyReadonlyArray2<'py, f64>,
    wall_forces: PyReadonlyArray2<'py, f64>,
    box_: Option<((f64, f64), (f64, f64))>,
    n_neighbors: usize,
    margin_diameters: f64,
    periodic: Option<PyPeriodic>,
) -> PyResult<Bound<'py, PyDict>> {
    let periodic = periodic_box("periodic", periodic)?;
    let pos = rows2("positions", &positions)?;
    let rad = radii.as_array().to_vec();
    let c = ContactArrays::new(
        &pairs,
        &points,
        &forces,
        &wall_particles,
        &wall_points,
        &wall_forces,
    )?;
    let boundary = walls_box(box_);
    let params = hetero_analysis::PackingParams {
        n_neighbors,
        margin_diameters,
    };
    let s = py
        .detach(|| {
            hetero_analysis::packing_structure(
                &pos,
                &rad,
                &c.view().with_periodic(periodic),
                &boundary,
                &params,
            )
        })
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    let n = s.psi6_particle.len();
    let flat: Vec<f64> = s.psi6_particle.iter().flat_map(|p| [p[0], p[1]]).collect();
    d.set_item(
        "psi6_particle",
        Array2::from_shape_vec((n, 2), flat)
            .expect("n x 2 elements")
            .into_pyarray(py),
    )?;
    d.set_item("near_boundary", s.near_boundary.into_pyarray(py))?;
    d.set_item("psi6", s.psi6)?;
    d.set_item("psi6_global", s.psi6_global)?;
    d.set_item("n_included", s.n_included)?;
    d.set_item("mechanical_coordination", s.mechanical_coordination)?;
    d.set_item("rattlers", s.rattlers)?;
    d.set_item("mean_overlap", s.mean_overlap)?;
    d.set_item("max_overlap", s.max_overlap)?;
    d.set_item("n_overlaps", s.n_overlaps)?;
    d.set_item("porosity", s.porosity)?;
    Ok(d)
}

/// The contact fabric tensor of the disk–disk contacts, its anisotropy and major
/// direction, and each contact's normal angle (degrees in [0, 180)); with
/// `force_weighted`, each contact weighs by its normal force.
#[pyfunction]
#[pyo3(signature = (positions, pairs, points, forces, wall_particles, wall_points, wall_forces, *, force_weighted=false, periodic=None))]
#[allow(clippy::too_many_arguments)]
pub fn fabric<'py>(
    py: Python<'py>,
    positions: PyReadonlyArray2<'py, f64>,
    pairs: PyReadonlyArray2<'py, i64>,
    points: PyReadonlyArray2<'py, f64>,
    forces: PyReadonlyArray2<'py, f64>,
    wall_particles: PyReadonlyArray1<'py, i64>,
    wall_points: PyReadonlyArray2<'py, f64>,
    wall_forces: PyReadonlyArray2<'py, f64>,
    force_weighted: bool,
    periodic: Option<PyPeriodic>,
) -> PyResult<Bound<'py, PyDict>> {
    let periodic = periodic_box("periodic", periodic)?;
    let pos = rows2("positions", &positions)?;
    // Wall contacts are checked with the rest and not counted in the fabric.
    let c = ContactArrays::new(
        &pairs,
        &points,
        &forces,
        &wall_particles,
        &wall_points,
        &wall_forces,
    )?;
    let f = py
        .detach(|| hetero_analysis::fabric(&pos, &c.view().with_periodic(periodic), force_weighted))
        .map_err(analysis_to_py)?;
    let d = PyDict::new(py);
    d.set_item(
        "tensor",
        Array2::from_shape_vec(
            (2, 2),
            vec![
                f.tensor[0][0],
                f.tensor[0][1],
                f.tensor[1][0],
                f.tensor[1][1],
            ],
        )
        .expect("2 x 2 elements")
        .into_pyarray(py),
    )?;
    d.set_item("anisotropy", f.anisotropy)?;
    d.set_item("direction_deg", f.direction_deg)?;
    d.set_item("angles_deg", f.angles_deg.into_pyarray(py))?;
    d.set_item("n_contacts", f.n_contacts)?;
    Ok(d)
}

/// The analyses' default parameters, from hetero-analysis's own `Default`s and
/// constants (the one place they are declared): `{analysis: {parameter: value}}` for
/// `heterogeneity`, `packing`, `strain`, `force_chains`, `first_peak`,
/// `couple_stress`, `shear_band` (the default threshold rule as `k_std` and
/// `threshold`), `consistency` (`CellGrid`'s counts) and `stress` (thickness and
/// weighting). The Python classes take their defaults from here.
#[pyfunction]
pub fn analysis_defaults(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    // `{analysis: {field: value}}`, each field read from the struct of that name.
    macro_rules! group {
        ($d:expr, $name:literal, $params:expr, [$($field:ident),+]) => {{
            let p = $params;
            let g = PyDict::new(py);
            $(g.set_item(stringify!($field), p.$field)?;)+
            $d.set_item($name, g)?;
        }};
    }
    let d = PyDict::new(py);
    let h = HeterogeneityParams::default();
    group!(d, "heterogeneity", h, [n_neighbors, margin_diameters]);
    let packing = hetero_analysis::PackingParams::default();
    group!(d, "packing", packing, [n_neighbors, margin_diameters]);
    // The strain's neighbours are the heterogeneity's shell (SPEC section 3).
    let strain = PyDict::new(py);
    strain.set_item("n_neighbors", h.n_neighbors)?;
    let tolerance = hetero_analysis::StrainParams::default().degeneracy_tolerance;
    strain.set_item("degeneracy_tolerance", tolerance)?;
    d.set_item("strain", strain)?;
    let chains = hetero_analysis::ForceChainParams::default();
    group!(
        d,
        "force_chains",
        chains,
        [max_angle_deg, min_particles, thickness]
    );
    let peak = hetero_analysis::PeakParams::default();
    group!(
        d,
        "first_peak",
        peak,
        [
            smoothing_window,
            prominence_fraction,
            min_prominence,
            min_rows_before,
            marker_window
        ]
    );
    let couple = hetero_analysis::SizeStudyParams::default();
    group!(
        d,
        "couple_stress",
        couple,
        [n_radii, n_centres, threshold, seed, thickness]
    );
    // The rule of the band threshold as Python's two optional numbers.
    let band = PyDict::new(py);
    let (k_std, threshold) = match hetero_analysis::BandThreshold::default() {
        hetero_analysis::BandThreshold::MeanPlusStd(k) => (Some(k), None),
        hetero_analysis::BandThreshold::Absolute(t) => (None, Some(t)),
        hetero_analysis::BandThreshold::Otsu => (None, None),
    };
    band.set_item("k_std", k_std)?;
    band.set_item("threshold", threshold)?;
    d.set_item("shear_band", band)?;
    let grid = PyDict::new(py);
    grid.set_item("nx", hetero_analysis::CellGrid::DEFAULT_NX)?;
    grid.set_item("ny", hetero_analysis::CellGrid::DEFAULT_NY)?;
    grid.set_item("min_count", hetero_analysis::CellGrid::DEFAULT_MIN_COUNT)?;
    d.set_item("consistency", grid)?;
    let stress = PyDict::new(py);
    stress.set_item("thickness", hetero_analysis::DEFAULT_THICKNESS)?;
    let weighting = weighting_name(hetero_analysis::Weighting::default());
    stress.set_item("weighting", weighting)?;
    d.set_item("stress", stress)?;
    Ok(d)
}

/// The keyword arguments of [`validate_analysis_params`], taken one by one: each
/// taker removes its keyword, so what is left at the end is unknown.
struct Keywords<'py> {
    analysis: String,
    left: Bound<'py, PyDict>,
}

/// The type and repr of `v`, for an error message.
fn described(v: &Bound<'_, PyAny>) -> String {
    let ty = v
        .get_type()
        .name()
        .map_or_else(|_| "?".to_string(), |n| n.to_string());
    let repr = v.repr().map_or_else(|_| "?".to_string(), |r| r.to_string());
    format!("{ty} {repr}")
}

impl<'py> Keywords<'py> {
    fn new(analysis: &str, params: Option<&Bound<'py, PyDict>>, py: Python<'py>) -> PyResult<Self> {
        let left = match params {
            Some(p) => p.copy()?,
            None => PyDict::new(py),
        };
        Ok(Keywords {
            analysis: analysis.to_string(),
            left,
        })
    }

    fn take(&self, name: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let v = self.left.get_item(name)?;
        if v.is_some() {
            self.left.del_item(name)?;
        }
        Ok(v)
    }

    /// A Python int (not a bool) of at most `max`: another type is a `TypeError`, a
    /// value out of `0..=max` an `AnalysisError`, both naming `name`.
    fn integer(&self, name: &'static str, max: u128) -> PyResult<Option<u128>> {
        let Some(v) = self.take(name)? else {
            return Ok(None);
        };
        let int = if v.is_instance_of::<pyo3::types::PyBool>() {
            None
        } else {
            v.extract::<i128>().ok()
        };
        let Some(int) = int else {
            return Err(PyTypeError::new_err(format!(
                "`{name}` must be an int, got {}",
                described(&v)
            )));
        };
        let reason = match u128::try_from(int) {
            Ok(u) if u <= max => return Ok(Some(u)),
            Ok(_) => format!("{int} must be at most {max}"),
            Err(_) => format!("{int} must be >= 0"),
        };
        Err(analysis_to_py(
            hetero_analysis::AnalysisError::InvalidParameter {
                argument: name,
                reason,
            },
        ))
    }

    fn usize(&self, name: &'static str, into: &mut usize) -> PyResult<()> {
        if let Some(u) = self.integer(name, usize::MAX as u128)? {
            *into = u as usize;
        }
        Ok(())
    }

    fn u64(&self, name: &'static str, into: &mut u64) -> PyResult<()> {
        if let Some(u) = self.integer(name, u128::from(u64::MAX))? {
            *into = u as u64;
        }
        Ok(())
    }

    /// A number (anything `float()` takes but a string); another type is a `TypeError`
    /// naming `name`. The range is `validate`'s.
    fn number(&self, v: &Bound<'py, PyAny>, name: &str) -> PyResult<f64> {
        v.extract::<f64>().map_err(|_| {
            PyTypeError::new_err(format!("`{name}` must be a number, got {}", described(v)))
        })
    }

    fn f64(&self, name: &'static str, into: &mut f64) -> PyResult<()> {
        if let Some(v) = self.take(name)? {
            *into = self.number(&v, name)?;
        }
        Ok(())
    }

    /// None or a number.
    fn opt_f64(&self, name: &'static str, into: &mut Option<f64>) -> PyResult<()> {
        if let Some(v) = self.take(name)? {
            *into = if v.is_none() {
                None
            } else {
                Some(self.number(&v, name)?)
            };
        }
        Ok(())
    }

    /// Every keyword taken, else a `TypeError` naming the first one left.
    fn finish(self) -> PyResult<()> {
        match self.left.keys().iter().next() {
            None => Ok(()),
            Some(k) => Err(PyTypeError::new_err(format!(
                "{:?} has no parameter `{k}`",
                self.analysis
            ))),
        }
    }
}

/// The analyses [`validate_analysis_params`] knows, as its error lists them.
const ANALYSES: &str = "heterogeneity, packing, strain, force_chains, first_peak, \
                        couple_stress, shear_band, modes, consistency, stress";

/// Checks the parameters of one analysis as hetero-analysis does, before any data:
/// builds the analysis's parameter struct from its `Default` and the keywords given
/// (named as `analysis_defaults` and the struct's fields name them) and calls its
/// `validate`. A bad value raises `AnalysisError` naming the parameter, the very
/// error the analysis itself raises on it; a value of the wrong type or an unknown
/// keyword a `TypeError` naming it; an unknown analysis a `ValueError`. `analysis` is
/// one of `heterogeneity`, `packing`, `strain` (with the fit's `n_neighbors`),
/// `force_chains`, `first_peak`, `couple_stress` (every field of `SizeStudyParams`),
/// `shear_band` (`k_std`, `threshold`), `modes` (`ModeParams`), `consistency` (`nx`,
/// `ny`, `min_count`) and `stress` (`thickness`, `weighting`).
#[pyfunction]
#[pyo3(signature = (analysis, **params))]
pub fn validate_analysis_params(
    py: Python<'_>,
    analysis: &str,
    params: Option<&Bound<'_, PyDict>>,
) -> PyResult<()> {
    use hetero_analysis as ha;
    let kw = Keywords::new(analysis, params, py)?;
    let checked: ha::Result<()> = match analysis {
        "heterogeneity" => {
            let mut p = ha::HeterogeneityParams::default();
            kw.usize("n_neighbors", &mut p.n_neighbors)?;
            kw.f64("margin_diameters", &mut p.margin_diameters)?;
            kw.finish()?;
            p.validate()
        }
        "packing" => {
            let mut p = ha::PackingParams::default();
            kw.usize("n_neighbors", &mut p.n_neighbors)?;
            kw.f64("margin_diameters", &mut p.margin_diameters)?;
            kw.finish()?;
            p.validate()
        }
        "strain" => {
            let mut p = ha::StrainParams::default();
            // The fit's shell, as `particle_strain` takes it (not a field of the struct).
            let mut n_neighbors = ha::HeterogeneityParams::default().n_neighbors;
            kw.usize("n_neighbors", &mut n_neighbors)?;
            kw.f64("degeneracy_tolerance", &mut p.degeneracy_tolerance)?;
            kw.finish()?;
            ha::StrainParams::validate_n_neighbors(n_neighbors).and_then(|()| p.validate())
        }
        "force_chains" => {
            let mut p = ha::ForceChainParams::default();
            kw.f64("max_angle_deg", &mut p.max_angle_deg)?;
            kw.usize("min_particles", &mut p.min_particles)?;
            kw.f64("thickness", &mut p.thickness)?;
            kw.finish()?;
            p.validate()
        }
        "first_peak" => {
            let mut p = ha::PeakParams::default();
            kw.usize("smoothing_window", &mut p.smoothing_window)?;
            kw.f64("prominence_fraction", &mut p.prominence_fraction)?;
            kw.opt_f64("min_prominence", &mut p.min_prominence)?;
            kw.usize("min_rows_before", &mut p.min_rows_before)?;
            kw.usize("marker_window", &mut p.marker_window)?;
            kw.finish()?;
            p.validate()
        }
        "couple_stress" => {
            let mut p = ha::SizeStudyParams::default();
            kw.usize("n_radii", &mut p.n_radii)?;
            kw.usize("n_centres", &mut p.n_centres)?;
            if let Some(c) = kw.take("centres")? {
                p.centres = if c.is_none() {
                    None
                } else {
                    let a = c.extract::<PyReadonlyArray2<'_, f64>>().map_err(|_| {
                        PyTypeError::new_err(format!(
                            "`centres` must be None or a float64 array of shape (M, 2), got {}",
                            described(&c)
                        ))
                    })?;
                    Some(rows2("centres", &a)?)
                };
            }
            kw.f64("centre_fraction", &mut p.centre_fraction)?;
            kw.u64("seed", &mut p.seed)?;
            kw.f64("threshold", &mut p.threshold)?;
            kw.f64("thickness", &mut p.thickness)?;
            kw.opt_f64("diameter", &mut p.diameter)?;
            kw.opt_f64("mean_stress", &mut p.mean_stress)?;
            kw.f64("negligible_j", &mut p.negligible_j)?;
            kw.finish()?;
            p.validate()
        }
        "shear_band" => {
            let (mut k_std, mut threshold) = (None, None);
            kw.opt_f64("k_std", &mut k_std)?;
            kw.opt_f64("threshold", &mut threshold)?;
            kw.finish()?;
            band_threshold(k_std, threshold)?;
            Ok(())
        }
        "modes" => {
            let mut p = ha::ModeParams::default();
            kw.f64("link_distance", &mut p.link_distance)?;
            kw.usize("min_part_particles", &mut p.min_part_particles)?;
            kw.f64("min_part_fraction", &mut p.min_part_fraction)?;
            kw.f64("min_connected_fraction", &mut p.min_connected_fraction)?;
            kw.f64("local_radius", &mut p.local_radius)?;
            kw.f64("min_anisotropy", &mut p.min_anisotropy)?;
            kw.f64("min_oriented_fraction", &mut p.min_oriented_fraction)?;
            kw.f64("min_orientation_fraction", &mut p.min_orientation_fraction)?;
            kw.f64("min_separation_deg", &mut p.min_separation_deg)?;
            kw.f64("axis_exclusion_deg", &mut p.axis_exclusion_deg)?;
            kw.finish()?;
            p.validate()
        }
        "consistency" => {
            // The grid's box comes with the data; a unit box stands in for it, so only
            // the counts are checked here.
            let mut g = ha::CellGrid {
                min: [0.0, 0.0],
                max: [1.0, 1.0],
                nx: ha::CellGrid::DEFAULT_NX,
                ny: ha::CellGrid::DEFAULT_NY,
                min_count: ha::CellGrid::DEFAULT_MIN_COUNT,
            };
            kw.usize("nx", &mut g.nx)?;
            kw.usize("ny", &mut g.ny)?;
            kw.usize("min_count", &mut g.min_count)?;
            kw.finish()?;
            g.validate()
        }
        "stress" => {
            let mut thickness = ha::DEFAULT_THICKNESS;
            kw.f64("thickness", &mut thickness)?;
            if let Some(w) = kw.take("weighting")? {
                let name = w.extract::<String>().map_err(|_| {
                    PyTypeError::new_err(format!(
                        "`weighting` must be a str, got {}",
                        described(&w)
                    ))
                })?;
                weighting_of(&name)?;
            }
            kw.finish()?;
            ha::check_thickness(thickness)
        }
        other => {
            return Err(PyValueError::new_err(format!(
                "no analysis {other:?}: one of {ANALYSES}"
            )));
        }
    };
    checked.map_err(analysis_to_py)
}
