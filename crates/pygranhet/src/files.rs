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

fn read_f64(g: &hdf5::Group, name: &str) -> hdf5::Result<Vec<f64>> {
    g.dataset(name)?.read_raw::<f64>()
}

fn read_i64(g: &hdf5::Group, name: &str) -> hdf5::Result<Vec<i64>> {
    g.dataset(name)?.read_raw::<i64>()
}

fn pairs_of(flat: &[f64]) -> Vec<[f64; 2]> {
    flat.chunks_exact(2).map(|c| [c[0], c[1]]).collect()
}

/// What a snapshot holds beyond [`read_run`]'s summary, read from the layout that
/// `dem_core::io` documents (`/snapshots/NNNNNN/{particles,walls,contacts}`):
/// velocities and spins, the walls, and every contact split as
/// `Simulation.contacts()` splits them (disk–disk force on the first particle).
struct SnapshotArrays {
    velocities: Vec<[f64; 2]>,
    spins: Vec<f64>,
    wall_points: Vec<[f64; 2]>,
    wall_normals: Vec<[f64; 2]>,
    wall_forces: Vec<[f64; 2]>,
    wall_stress: Vec<f64>,
    pairs: Vec<i64>,
    points: Vec<[f64; 2]>,
    forces: Vec<[f64; 2]>,
    normal_force: Vec<f64>,
    overlap: Vec<f64>,
    wall_particles: Vec<i64>,
    wall_index: Vec<i64>,
    wall_contact_points: Vec<[f64; 2]>,
    wall_contact_forces: Vec<[f64; 2]>,
}

fn read_snapshot_arrays(path: &Path, name: &str) -> hdf5::Result<SnapshotArrays> {
    let file = hdf5::File::open(path)?;
    let g = file.group(&format!("snapshots/{name}"))?;
    let (p, w, c) = (
        g.group("particles")?,
        g.group("walls")?,
        g.group("contacts")?,
    );
    let (i, j, kind) = (
        read_i64(&c, "i")?,
        read_i64(&c, "j")?,
        read_i64(&c, "kind")?,
    );
    let point = pairs_of(&read_f64(&c, "point")?);
    let force = pairs_of(&read_f64(&c, "force")?);
    let (fnm, overlap) = (read_f64(&c, "normal_force")?, read_f64(&c, "overlap")?);
    let m = i.len();
    if [
        j.len(),
        kind.len(),
        point.len(),
        force.len(),
        fnm.len(),
        overlap.len(),
    ]
    .iter()
    .any(|&l| l != m)
    {
        return Err(hdf5::Error::from("contact datasets of different lengths"));
    }
    let mut a = SnapshotArrays {
        velocities: pairs_of(&read_f64(&p, "velocity")?),
        spins: read_f64(&p, "spin")?,
        wall_points: pairs_of(&read_f64(&w, "point")?),
        wall_normals: pairs_of(&read_f64(&w, "normal")?),
        wall_forces: pairs_of(&read_f64(&w, "force")?),
        wall_stress: read_f64(&w, "stress")?,
        pairs: Vec::new(),
        points: Vec::new(),
        forces: Vec::new(),
        normal_force: Vec::new(),
        overlap: Vec::new(),
        wall_particles: Vec::new(),
        wall_index: Vec::new(),
        wall_contact_points: Vec::new(),
        wall_contact_forces: Vec::new(),
    };
    for k in 0..m {
        if kind[k] == 0 {
            a.pairs.extend([i[k], j[k]]);
            a.points.push(point[k]);
            a.forces.push(force[k]);
            a.normal_force.push(fnm[k]);
            a.overlap.push(overlap[k]);
        } else {
            a.wall_particles.push(i[k]);
            a.wall_index.push(j[k]);
            a.wall_contact_points.push(point[k]);
            a.wall_contact_forces.push(force[k]);
        }
    }
    Ok(a)
}

/// Reads the snapshot group `name` (as listed by [`read_run`]) of a run file:
/// `velocities`, `spins`, `walls` (`point`, `normal`, `force`, `stress`) and
/// `contacts` with the keys of `Simulation.contacts()`.
#[pyfunction]
pub fn read_snapshot<'py>(py: Python<'py>, path: &str, name: &str) -> PyResult<Bound<'py, PyDict>> {
    let p = Path::new(path);
    let a = py
        .detach(|| read_snapshot_arrays(p, name))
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
    let n = a.pairs.len() / 2;
    c.set_item(
        "pairs",
        ndarray::Array2::from_shape_vec((n, 2), a.pairs)
            .expect("n x 2 elements")
            .into_pyarray(py),
    )?;
    c.set_item("points", to_array2(py, a.points))?;
    c.set_item("forces", to_array2(py, a.forces))?;
    c.set_item("normal_force", a.normal_force.into_pyarray(py))?;
    c.set_item("overlap", a.overlap.into_pyarray(py))?;
    c.set_item("wall_particles", a.wall_particles.into_pyarray(py))?;
    c.set_item("wall_index", a.wall_index.into_pyarray(py))?;
    c.set_item("wall_points", to_array2(py, a.wall_contact_points))?;
    c.set_item("wall_forces", to_array2(py, a.wall_contact_forces))?;
    d.set_item("contacts", c)?;
    Ok(d)
}
