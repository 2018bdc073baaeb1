//! The HDF5 file of a run, written crash-safe.
//!
//! Layout (format `granhet-biaxial`, version 1):
//! - root attributes: `format`, `format_version`, `software_version`, `scene` (the
//!   experiment as TOML), `seed`, `status` (`running` or `complete`), `checkpoints`;
//! - `/timeseries/<column>`: 1-D resizable, chunked, deflated `f64` datasets, one per
//!   entry of [`COLUMNS`];
//! - `/snapshots/NNNNNN/`: attributes `step`, `time`, `phase`, `axial_strain`,
//!   `label`; groups `particles` (`position` n x 2, `velocity` n x 2, `spin`,
//!   `angle`, `radius`, by particle id), `walls` (`point`, `normal`, `velocity`,
//!   `force` 4 x 2, `stress` 4) and `contacts` (`i`, `j`, `kind` (0 particle, 1 wall:
//!   then `j` is the wall index), `point`, `normal`, `tangential_force`, `force`,
//!   `history` m x 2, `normal_force`, `overlap` m, `image` m x 2);
//! - `/checkpoints/NNNNNN/`: attributes `step`, `timeseries_rows`, `snapshots`; one
//!   dataset per array of [`super::state::to_arrays`].
//!
//! Crash safety: the file is written as `<name>.part` and renamed when the run is
//! complete. Rows and snapshots are held in memory between checkpoints and the file
//! is open only while a checkpoint is written (then closed, which flushes it), so a
//! process killed between checkpoints leaves a file that is consistent up to its last
//! checkpoint.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hdf5::types::VarLenUnicode;

use crate::Partner;
use crate::protocol::{COLUMNS, Phase, ProtocolState, Row, Snapshot};

use super::IoError;
use super::state::{NamedArray, Values, from_arrays, to_arrays};

/// The format name in the root attribute `format`.
pub const FORMAT: &str = "granhet-biaxial";
/// The format version in the root attribute `format_version`.
/// Version 2 added the shearing keys of the scene (`test.shear_damping*`,
/// `test.ramp_strain`, `test.shear_servo_cap`, `output.strain_interval`) and five time-series columns
/// (`q_interior` to `porosity`); a version 1 file resumes with its shearing as it
/// began ([`crate::protocol::BiaxialConfig::legacy_shearing`]) and reads its missing
/// columns as NaN.
pub const FORMAT_VERSION: i64 = 2;

/// The path a run writes to until it completes: `<path>.part`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".part");
    PathBuf::from(s)
}

fn h5err(path: &Path, e: hdf5::Error) -> IoError {
    IoError::Hdf5 {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

fn text(s: &str) -> Result<VarLenUnicode, hdf5::Error> {
    s.parse::<VarLenUnicode>()
        .map_err(|e| hdf5::Error::from(e.to_string().as_str()))
}

fn set_str(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
    if loc.attr(name).is_ok() {
        loc.delete_attr(name)?;
    }
    loc.new_attr::<VarLenUnicode>()
        .create(name)?
        .write_scalar(&text(value)?)
}

fn set_f64(loc: &hdf5::Location, name: &str, value: f64) -> hdf5::Result<()> {
    if loc.attr(name).is_ok() {
        loc.delete_attr(name)?;
    }
    loc.new_attr::<f64>().create(name)?.write_scalar(&value)
}

fn set_i64(loc: &hdf5::Location, name: &str, value: i64) -> hdf5::Result<()> {
    if loc.attr(name).is_ok() {
        loc.delete_attr(name)?;
    }
    loc.new_attr::<i64>().create(name)?.write_scalar(&value)
}

/// Attribute that marks a checkpoint group as completely written.
const COMPLETE: &str = "complete";

/// Whether a checkpoint group was completely written (its marker is the last write).
fn is_complete(g: &hdf5::Group) -> bool {
    g.attr(COMPLETE)
        .and_then(|a| a.read_scalar::<i64>())
        .is_ok_and(|v| v == 1)
}

/// Names of the completely written checkpoint groups, in order.
fn complete_checkpoints(cps: &hdf5::Group) -> hdf5::Result<Vec<String>> {
    let mut names = cps.member_names()?;
    names.sort();
    Ok(names
        .into_iter()
        .filter(|n| cps.group(n).is_ok_and(|g| is_complete(&g)))
        .collect())
}

fn get_i64(loc: &hdf5::Location, name: &str) -> hdf5::Result<i64> {
    loc.attr(name)?.read_scalar::<i64>()
}

pub(super) fn get_str(loc: &hdf5::Location, name: &str) -> hdf5::Result<String> {
    Ok(loc.attr(name)?.read_scalar::<VarLenUnicode>()?.to_string())
}

fn shape(rows: usize, cols: usize) -> Vec<usize> {
    if cols == 1 {
        vec![rows]
    } else {
        vec![rows, cols]
    }
}

/// Rows per chunk of the compressed snapshot and checkpoint datasets [choice]: 64 KB
/// to 192 KB chunks, large enough for deflate, small enough to read a slice.
const CHUNK_ROWS: usize = 8192;

/// Deflate level of every dataset [choice]: 1, after the byte shuffle. Shuffled
/// doubles compress about as well at level 1 as unshuffled ones at level 4, and zlib's
/// levels from 4 up (its slow match search) took 3 % of the paper preset's time.
const DEFLATE: u8 = 1;

/// A chunked, shuffled, deflated dataset of `cols` columns (none when empty).
fn write<T: hdf5::H5Type>(
    g: &hdf5::Group,
    name: &str,
    data: &[T],
    cols: usize,
) -> hdf5::Result<()> {
    let rows = data.len() / cols;
    let mut b = g.new_dataset::<T>().shape(shape(rows, cols));
    if rows > 0 {
        b = b
            .chunk(shape(rows.min(CHUNK_ROWS), cols))
            .shuffle()
            .deflate(DEFLATE);
    }
    b.create(name)?.write_raw(data)
}

fn flat2(v: impl IntoIterator<Item = [f64; 2]>) -> Vec<f64> {
    v.into_iter().flatten().collect()
}

/// A run's file while it is written.
#[derive(Debug)]
pub struct RunWriter {
    path: PathBuf,
    part: PathBuf,
    rows: Vec<Row>,
    snapshots: Vec<(String, Snapshot)>,
    rows_written: usize,
    snapshots_written: usize,
    checkpoints_written: usize,
    format_version: i64,
}

impl RunWriter {
    /// Creates `<path>.part` with the root attributes and empty time series.
    /// Without `force` an existing `path`, `<path>.part` or XDMF sidecar (which the
    /// completed run writes) is an error; nothing is overwritten.
    pub fn create(path: &Path, scene_toml: &str, seed: u64, force: bool) -> Result<Self, IoError> {
        let part = partial_path(path);
        let sidecar = super::xdmf::sidecar_path(path);
        if !force {
            for p in [path, part.as_path(), sidecar.as_path()] {
                if p.exists() {
                    return Err(IoError::Exists {
                        path: p.display().to_string(),
                    });
                }
            }
        }
        // A plain create first: it reports an unwritable place as the OS says it.
        std::fs::File::create(&part).map_err(|e| IoError::Create {
            path: part.display().to_string(),
            message: e.to_string(),
        })?;
        let file = hdf5::File::create(&part).map_err(|e| h5err(&part, e))?;
        let init = || -> hdf5::Result<()> {
            set_str(&file, "format", FORMAT)?;
            set_i64(&file, "format_version", FORMAT_VERSION)?;
            set_str(&file, "software_version", env!("CARGO_PKG_VERSION"))?;
            set_str(&file, "scene", scene_toml)?;
            file.new_attr::<u64>().create("seed")?.write_scalar(&seed)?;
            set_str(&file, "status", "running")?;
            set_i64(&file, "checkpoints", 0)?;
            let ts = file.create_group("timeseries")?;
            for name in COLUMNS {
                ts.new_dataset::<f64>()
                    .shape(0..)
                    .chunk(1024)
                    .shuffle()
                    .deflate(DEFLATE)
                    .create(name)?;
            }
            file.create_group("snapshots")?;
            file.create_group("checkpoints")?;
            Ok(())
        };
        init().map_err(|e| h5err(&part, e))?;
        file.close().map_err(|e| h5err(&part, e))?;
        Ok(RunWriter {
            path: path.to_path_buf(),
            part,
            rows: Vec::new(),
            snapshots: Vec::new(),
            rows_written: 0,
            snapshots_written: 0,
            checkpoints_written: 0,
            format_version: FORMAT_VERSION,
        })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path written until completion.
    pub fn partial(&self) -> &Path {
        &self.part
    }

    /// The format version of the file (older than [`FORMAT_VERSION`] for a resumed
    /// file written by an earlier version).
    pub fn format_version(&self) -> i64 {
        self.format_version
    }

    /// Checkpoints written so far.
    pub fn checkpoints(&self) -> usize {
        self.checkpoints_written
    }

    /// Queues a time-series row (written at the next checkpoint).
    pub fn push_row(&mut self, row: Row) {
        self.rows.push(row);
    }

    /// Queues a snapshot (written at the next checkpoint).
    pub fn push_snapshot(&mut self, label: String, snapshot: Snapshot) {
        self.snapshots.push((label, snapshot));
    }

    /// Writes the queued rows and snapshots and a checkpoint of `state`, then closes
    /// the file.
    pub fn checkpoint(&mut self, state: &ProtocolState) -> Result<(), IoError> {
        self.write(state, false)
    }

    /// The last checkpoint, marks the file complete, renames it to its final name
    /// and writes the XDMF sidecar next to it. Returns the sidecar's path.
    pub fn finish(mut self, state: &ProtocolState) -> Result<PathBuf, IoError> {
        self.write(state, true)?;
        std::fs::rename(&self.part, &self.path).map_err(|e| IoError::Create {
            path: self.path.display().to_string(),
            message: e.to_string(),
        })?;
        super::xdmf::write_sidecar(&self.path)
    }

    fn write(&mut self, state: &ProtocolState, complete: bool) -> Result<(), IoError> {
        let part = self.part.clone();
        let file = hdf5::File::open_rw(&part).map_err(|e| h5err(&part, e))?;
        let mut run = || -> hdf5::Result<()> {
            let ts = file.group("timeseries")?;
            let (old, new) = (self.rows_written, self.rows_written + self.rows.len());
            if new > old {
                for (c, name) in COLUMNS.iter().enumerate() {
                    let ds = ts.dataset(name)?;
                    ds.resize(new)?;
                    let col: Vec<f64> = self.rows.iter().map(|r| r[c]).collect();
                    ds.write_slice(&col, old..new)?;
                }
            }
            let snaps = file.group("snapshots")?;
            for (label, s) in &self.snapshots {
                let g = snaps.create_group(&format!("{:06}", self.snapshots_written))?;
                write_snapshot(&g, label, s)?;
                self.snapshots_written += 1;
            }
            let cps = file.group("checkpoints")?;
            let g = cps.create_group(&format!("{:06}", self.checkpoints_written))?;
            set_i64(&g, "step", state.sim.step as i64)?;
            set_i64(&g, "timeseries_rows", new as i64)?;
            set_i64(&g, "snapshots", self.snapshots_written as i64)?;
            for a in to_arrays(state) {
                write_array(&g, &a)?;
            }
            // Written last: a group without it was cut by a kill during this write.
            set_i64(&g, COMPLETE, 1)?;
            self.checkpoints_written += 1;
            set_i64(&file, "checkpoints", self.checkpoints_written as i64)?;
            if complete {
                set_str(&file, "status", "complete")?;
            }
            self.rows_written = new;
            Ok(())
        };
        run().map_err(|e| h5err(&part, e))?;
        file.close().map_err(|e| h5err(&part, e))?;
        self.rows.clear();
        self.snapshots.clear();
        Ok(())
    }

    /// Opens an interrupted run for resuming: `path` is the final name or the
    /// `.part` file. The time series and snapshots are cut back to the last
    /// checkpoint, whose state is returned with the scene TOML.
    pub fn resume(path: &Path) -> Result<(Self, String, ProtocolState), IoError> {
        let (final_path, part) = match path.to_str().and_then(|s| s.strip_suffix(".part")) {
            Some(stem) => (PathBuf::from(stem), path.to_path_buf()),
            None => (path.to_path_buf(), partial_path(path)),
        };
        if !part.exists() {
            if final_path.exists() {
                return Err(IoError::Complete {
                    path: final_path.display().to_string(),
                });
            }
            return Err(IoError::Create {
                path: part.display().to_string(),
                message: "no such file".into(),
            });
        }
        let file = hdf5::File::open_rw(&part).map_err(|e| h5err(&part, e))?;
        let read = || -> Result<(String, ProtocolState, usize, usize, usize, i64), IoError> {
            let e = |x: hdf5::Error| h5err(&part, x);
            let format = get_str(&file, "format").map_err(e)?;
            if format != FORMAT {
                return Err(IoError::Checkpoint(format!(
                    "{} is a `{format}` file, not `{FORMAT}`",
                    part.display()
                )));
            }
            let version = get_i64(&file, "format_version").map_err(e)?;
            if !(1..=FORMAT_VERSION).contains(&version) {
                return Err(IoError::Checkpoint(format!(
                    "{} has format version {version}; this granhet reads versions 1 to {FORMAT_VERSION}",
                    part.display()
                )));
            }
            let scene = get_str(&file, "scene").map_err(e)?;
            let cps = file.group("checkpoints").map_err(e)?;
            let names = complete_checkpoints(&cps).map_err(e)?;
            let Some(last) = names.last() else {
                return Err(IoError::NoCheckpoint {
                    path: part.display().to_string(),
                });
            };
            // A group a kill cut short (after the last complete one) is removed, so
            // the numbering continues from the checkpoint the run resumes from.
            for n in cps.member_names().map_err(e)? {
                if n.as_str() > last.as_str() {
                    cps.unlink(&n).map_err(e)?;
                }
            }
            let g = cps.group(last).map_err(e)?;
            let rows = get_i64(&g, "timeseries_rows").map_err(e)? as usize;
            let snaps = get_i64(&g, "snapshots").map_err(e)? as usize;
            let state = from_arrays(read_arrays(&g).map_err(e)?)?;
            // Anything after the last checkpoint (a kill during a write) is cut.
            let ts = file.group("timeseries").map_err(e)?;
            for name in COLUMNS {
                if ts.link_exists(name) {
                    ts.dataset(name).map_err(e)?.resize(rows).map_err(e)?;
                } else {
                    // A column an older version did not record: NaN up to here.
                    let ds = ts
                        .new_dataset::<f64>()
                        .shape(0..)
                        .chunk(1024)
                        .shuffle()
                        .deflate(DEFLATE)
                        .create(name)
                        .map_err(e)?;
                    ds.resize(rows).map_err(e)?;
                    ds.write_slice(&vec![f64::NAN; rows], 0..rows).map_err(e)?;
                }
            }
            let sg = file.group("snapshots").map_err(e)?;
            for n in sg.member_names().map_err(e)? {
                if n.parse::<usize>().map_or(true, |k| k >= snaps) {
                    sg.unlink(&n).map_err(e)?;
                }
            }
            Ok((scene, state, rows, snaps, names.len(), version))
        };
        let result = read();
        file.close().map_err(|e| h5err(&part, e))?;
        let (scene, state, rows, snaps, ncp, format_version) = result?;
        Ok((
            RunWriter {
                path: final_path,
                part,
                rows: Vec::new(),
                snapshots: Vec::new(),
                rows_written: rows,
                snapshots_written: snaps,
                checkpoints_written: ncp,
                format_version,
            },
            scene,
            state,
        ))
    }
}

fn write_array(g: &hdf5::Group, a: &NamedArray) -> hdf5::Result<()> {
    match &a.values {
        Values::F64(v) => write(g, a.name, v, a.cols),
        Values::I64(v) => write(g, a.name, v, a.cols),
    }
}

fn read_arrays(g: &hdf5::Group) -> hdf5::Result<BTreeMap<String, Values>> {
    let mut map = BTreeMap::new();
    for name in g.member_names()? {
        let ds = g.dataset(&name)?;
        let dt = ds.dtype()?;
        let values = if dt.is::<f64>() {
            Values::F64(ds.read_raw::<f64>()?)
        } else {
            Values::I64(ds.read_raw::<i64>()?)
        };
        map.insert(name, values);
    }
    Ok(map)
}

fn write_snapshot(g: &hdf5::Group, label: &str, s: &Snapshot) -> hdf5::Result<()> {
    set_i64(g, "step", s.step as i64)?;
    set_f64(g, "time", s.time)?;
    set_str(g, "phase", s.phase.name())?;
    set_f64(g, "axial_strain", s.axial_strain)?;
    set_str(g, "label", label)?;
    let p = g.create_group("particles")?;
    write(&p, "position", &flat2(s.positions.iter().copied()), 2)?;
    write(&p, "velocity", &flat2(s.velocities.iter().copied()), 2)?;
    write(&p, "spin", &s.spins, 1)?;
    write(&p, "angle", &s.angles, 1)?;
    write(&p, "radius", &s.radii, 1)?;
    let w = g.create_group("walls")?;
    write(&w, "point", &flat2(s.walls.iter().map(|w| w.point)), 2)?;
    write(&w, "normal", &flat2(s.walls.iter().map(|w| w.normal)), 2)?;
    write(
        &w,
        "velocity",
        &flat2(s.walls.iter().map(|w| w.velocity)),
        2,
    )?;
    write(&w, "force", &flat2(s.walls.iter().map(|w| w.force)), 2)?;
    write(&w, "stress", &s.wall_stress, 1)?;
    let c = g.create_group("contacts")?;
    let cs = &s.contacts;
    write(
        &c,
        "i",
        &cs.iter().map(|c| c.i as i64).collect::<Vec<_>>(),
        1,
    )?;
    let (j, kind): (Vec<i64>, Vec<i64>) = cs
        .iter()
        .map(|c| match c.j {
            Partner::Particle(j) => (j as i64, 0),
            Partner::Wall(w) => (w as i64, 1),
        })
        .unzip();
    write(&c, "j", &j, 1)?;
    write(&c, "kind", &kind, 1)?;
    write(&c, "point", &flat2(cs.iter().map(|c| c.point)), 2)?;
    write(&c, "normal", &flat2(cs.iter().map(|c| c.normal)), 2)?;
    write(
        &c,
        "tangential_force",
        &flat2(cs.iter().map(|c| c.tangential_force)),
        2,
    )?;
    write(&c, "force", &flat2(cs.iter().map(|c| c.force)), 2)?;
    write(&c, "history", &flat2(cs.iter().map(|c| c.history)), 2)?;
    write(
        &c,
        "normal_force",
        &cs.iter().map(|c| c.normal_force).collect::<Vec<_>>(),
        1,
    )?;
    write(
        &c,
        "overlap",
        &cs.iter().map(|c| c.overlap).collect::<Vec<_>>(),
        1,
    )?;
    write(
        &c,
        "image",
        &cs.iter()
            .flat_map(|c| [c.image[0] as i64, c.image[1] as i64])
            .collect::<Vec<_>>(),
        2,
    )?;
    Ok(())
}

/// A run's file read back.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFile {
    /// Root attribute `scene`: the experiment as TOML.
    pub scene: String,
    /// Root attribute `seed`.
    pub seed: u64,
    /// Root attribute `status`.
    pub status: String,
    /// Time series by column name.
    pub timeseries: BTreeMap<String, Vec<f64>>,
    /// The snapshots, in order.
    pub snapshots: Vec<SnapshotInfo>,
    /// Steps of the checkpoints, in order.
    pub checkpoint_steps: Vec<u64>,
}

/// What [`RunFile`] reports about a snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotInfo {
    /// Group name under `/snapshots`.
    pub name: String,
    /// Label.
    pub label: String,
    /// Step.
    pub step: u64,
    /// Time, s.
    pub time: f64,
    /// Phase.
    pub phase: String,
    /// Axial strain.
    pub axial_strain: f64,
    /// Radii by particle id, m.
    pub radii: Vec<f64>,
    /// Positions by particle id, m.
    pub positions: Vec<[f64; 2]>,
    /// Number of contacts.
    pub contacts: usize,
}

impl RunFile {
    /// Reads a run's file (complete or `.part`).
    pub fn read(path: &Path) -> Result<RunFile, IoError> {
        let e = |x: hdf5::Error| h5err(path, x);
        let file = hdf5::File::open(path).map_err(e)?;
        let ts = file.group("timeseries").map_err(e)?;
        let mut timeseries = BTreeMap::new();
        let rows = ts.dataset("step").map_err(e)?.size();
        for name in COLUMNS {
            // Columns a version 1 file lacks read as NaN.
            let col = if ts.link_exists(name) {
                ts.dataset(name).map_err(e)?.read_raw::<f64>().map_err(e)?
            } else {
                vec![f64::NAN; rows]
            };
            timeseries.insert(name.to_string(), col);
        }
        let sg = file.group("snapshots").map_err(e)?;
        let mut names = sg.member_names().map_err(e)?;
        names.sort();
        let mut snapshots = Vec::new();
        for n in names {
            let g = sg.group(&n).map_err(e)?;
            let pos = g
                .dataset("particles/position")
                .map_err(e)?
                .read_raw::<f64>()
                .map_err(e)?;
            snapshots.push(SnapshotInfo {
                label: get_str(&g, "label").map_err(e)?,
                step: get_i64(&g, "step").map_err(e)? as u64,
                time: g.attr("time").map_err(e)?.read_scalar().map_err(e)?,
                phase: get_str(&g, "phase").map_err(e)?,
                axial_strain: g
                    .attr("axial_strain")
                    .map_err(e)?
                    .read_scalar()
                    .map_err(e)?,
                radii: g
                    .dataset("particles/radius")
                    .map_err(e)?
                    .read_raw()
                    .map_err(e)?,
                positions: pos.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
                contacts: g.dataset("contacts/i").map_err(e)?.size(),
                name: n,
            });
        }
        let cps = file.group("checkpoints").map_err(e)?;
        let mut checkpoint_steps = Vec::new();
        for n in complete_checkpoints(&cps).map_err(e)? {
            let g = cps.group(&n).map_err(e)?;
            checkpoint_steps.push(get_i64(&g, "step").map_err(e)? as u64);
        }
        Ok(RunFile {
            scene: get_str(&file, "scene").map_err(e)?,
            seed: file
                .attr("seed")
                .map_err(e)?
                .read_scalar::<u64>()
                .map_err(e)?,
            status: get_str(&file, "status").map_err(e)?,
            timeseries,
            snapshots,
            checkpoint_steps,
        })
    }

    /// The state of the last checkpoint.
    pub fn last_state(path: &Path) -> Result<ProtocolState, IoError> {
        let e = |x: hdf5::Error| h5err(path, x);
        let file = hdf5::File::open(path).map_err(e)?;
        let cps = file.group("checkpoints").map_err(e)?;
        let names = complete_checkpoints(&cps).map_err(e)?;
        let Some(last) = names.last() else {
            return Err(IoError::NoCheckpoint {
                path: path.display().to_string(),
            });
        };
        from_arrays(read_arrays(&cps.group(last).map_err(e)?).map_err(e)?)
    }
}

/// Everything a snapshot holds beyond [`SnapshotInfo`]: velocities and spins, the
/// walls, and every contact, split into disk–disk contacts (force on the first
/// particle) and disk–wall contacts (force on the particle).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SnapshotDetail {
    /// Velocities by particle id, m/s.
    pub velocities: Vec<[f64; 2]>,
    /// Spins by particle id, rad/s.
    pub spins: Vec<f64>,
    /// A point of each wall, m.
    pub wall_points: Vec<[f64; 2]>,
    /// Inward unit normal of each wall.
    pub wall_normals: Vec<[f64; 2]>,
    /// Force the particles exert on each wall, N.
    pub wall_forces: Vec<[f64; 2]>,
    /// Compression-positive stress on each wall, Pa.
    pub wall_stress: Vec<f64>,
    /// Disk–disk contacts: particle ids `[i, j]`.
    pub pairs: Vec<[i64; 2]>,
    /// Disk–disk contact points, m.
    pub points: Vec<[f64; 2]>,
    /// Disk–disk contact forces on `i`, N.
    pub forces: Vec<[f64; 2]>,
    /// Disk–disk normal force magnitudes, N.
    pub normal_force: Vec<f64>,
    /// Disk–disk overlaps, m.
    pub overlap: Vec<f64>,
    /// Disk–wall contacts: particle ids.
    pub wall_particles: Vec<i64>,
    /// Disk–wall contacts: wall indices.
    pub wall_index: Vec<i64>,
    /// Disk–wall contact points, m.
    pub wall_contact_points: Vec<[f64; 2]>,
    /// Disk–wall contact forces on the particle, N.
    pub wall_contact_forces: Vec<[f64; 2]>,
}

impl SnapshotDetail {
    /// Reads the snapshot group `name` (a [`SnapshotInfo::name`]) of a run's file.
    pub fn read(path: &Path, name: &str) -> Result<SnapshotDetail, IoError> {
        let e = |x: hdf5::Error| h5err(path, x);
        let file = hdf5::File::open(path).map_err(e)?;
        let g = file.group(&format!("snapshots/{name}")).map_err(e)?;
        let f64s = |g: &hdf5::Group, n: &str| g.dataset(n)?.read_raw::<f64>();
        let i64s = |g: &hdf5::Group, n: &str| g.dataset(n)?.read_raw::<i64>();
        let two =
            |v: Vec<f64>| -> Vec<[f64; 2]> { v.chunks_exact(2).map(|c| [c[0], c[1]]).collect() };
        let (p, w, c) = (
            g.group("particles").map_err(e)?,
            g.group("walls").map_err(e)?,
            g.group("contacts").map_err(e)?,
        );
        let (i, j, kind) = (
            i64s(&c, "i").map_err(e)?,
            i64s(&c, "j").map_err(e)?,
            i64s(&c, "kind").map_err(e)?,
        );
        let point = two(f64s(&c, "point").map_err(e)?);
        let force = two(f64s(&c, "force").map_err(e)?);
        let fnm = f64s(&c, "normal_force").map_err(e)?;
        let overlap = f64s(&c, "overlap").map_err(e)?;
        let m = i.len();
        let lengths = [
            j.len(),
            kind.len(),
            point.len(),
            force.len(),
            fnm.len(),
            overlap.len(),
        ];
        if lengths.iter().any(|&l| l != m) {
            return Err(e(hdf5::Error::from(format!(
                "snapshot {name}: contact datasets of different lengths"
            ))));
        }
        let mut d = SnapshotDetail {
            velocities: two(f64s(&p, "velocity").map_err(e)?),
            spins: f64s(&p, "spin").map_err(e)?,
            wall_points: two(f64s(&w, "point").map_err(e)?),
            wall_normals: two(f64s(&w, "normal").map_err(e)?),
            wall_forces: two(f64s(&w, "force").map_err(e)?),
            wall_stress: f64s(&w, "stress").map_err(e)?,
            ..SnapshotDetail::default()
        };
        for k in 0..m {
            if kind[k] == 0 {
                d.pairs.push([i[k], j[k]]);
                d.points.push(point[k]);
                d.forces.push(force[k]);
                d.normal_force.push(fnm[k]);
                d.overlap.push(overlap[k]);
            } else {
                d.wall_particles.push(i[k]);
                d.wall_index.push(j[k]);
                d.wall_contact_points.push(point[k]);
                d.wall_contact_forces.push(force[k]);
            }
        }
        Ok(d)
    }
}

/// Phase names by code, for readers of the `phase` column.
pub fn phase_name(code: f64) -> Option<&'static str> {
    Phase::from_code(code as i64).map(Phase::name)
}
