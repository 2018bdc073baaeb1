//! The HDF5 file of a run, written crash-safe.
//!
//! Layout (format `granhet-biaxial`, version 4):
//! - root attributes: `format`, `format_version`, `software_version`, `scene` (the
//!   experiment as TOML), `seed`, `status` (`running` or `complete`), `checkpoints`
//!   (how many the run wrote);
//! - `/timeseries/<column>`: 1-D resizable, chunked, deflated `f64` datasets, one per
//!   entry of [`COLUMNS`];
//! - `/snapshots/NNNNNN/`: attributes `step`, `time`, `phase`, `axial_strain`,
//!   `label`; groups `particles` (`position` n x 2, `velocity` n x 2, `spin`,
//!   `angle`, `radius`, by particle id), `walls` (`point`, `normal`, `velocity`,
//!   `force` 4 x 2, `stress` 4) and `contacts` (`i`, `j`, `kind` (0 particle, 1 wall:
//!   then `j` is the wall index), `point`, `normal`, `tangential_force`, `force`,
//!   `history` m x 2, `normal_force`, `overlap` m, `image` m x 2);
//! - `/checkpoints/NNNNNN/`: in a complete file, the final state (attributes `step`,
//!   `timeseries_rows`, `snapshots`; one dataset per array of
//!   [`super::state::to_arrays`]: arrays, and each scalar of the state a dataset
//!   named after its field). Files of versions 1 and 2 hold every checkpoint of the
//!   run here; the versions of granhet that wrote versions 1 to 3 stored the scalars
//!   as positional vectors (read by [`super::state::from_version_1`]; a run of those
//!   formats resumed by this version keeps its format number and writes its new
//!   states named).
//!
//! Crash safety: the file is written as `<name>.part` and renamed when the run is
//! complete. While it runs, its checkpoints and snapshots are also written apart, in
//! `<name>.checkpoints/`, each file under a temporary name, synced and renamed
//! ([`super::apart`]), and only the newest `output.checkpoints_kept` checkpoints are
//! kept. Rows and snapshots are held in memory between checkpoints and the `.part`
//! file is open only while a checkpoint is written. A kill at any instant leaves the
//! checkpoint files complete, and resume rebuilds the `.part` file from the newest of
//! them, so a kill inside the run file's own update costs nothing.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hdf5::types::VarLenUnicode;

use crate::Partner;
use crate::protocol::{COLUMNS, Phase, ProtocolState, Row, Snapshot};

use super::{IoError, apart, heap};

use super::state::{NamedArray, Values, from_arrays, to_arrays};

/// The format name in the root attribute `format`.
pub const FORMAT: &str = "granhet-biaxial";
/// The format version in the root attribute `format_version`.
/// Version 3 keeps the checkpoints of a running run apart
/// (`<name>.checkpoints/checkpoint-<step>.h5`, the newest few) and only the final
/// state in a complete file; versions 1 and 2 kept every checkpoint inside, and
/// resume converts them. Version 2 added the shearing keys of the scene (`test.shear_damping*`,
/// `test.ramp_strain`, `test.shear_servo_cap`, `output.strain_interval`) and five time-series columns
/// (`q_interior` to `porosity`); a version 1 file resumes with its shearing as it
/// began ([`crate::protocol::BiaxialConfig::legacy_shearing`]) and reads its missing
/// columns as NaN. Version 4 stores each scalar of a checkpoint's state as a dataset
/// named after its field (`law.kn`, `energy.kinetic_translation`, `step`) where the
/// writers of versions 1 to 3 had positional vectors (`law`, `energy`, `counters`);
/// both read, told apart by the state's datasets, since a run of an older format
/// resumed by this version keeps its number (it says how the scene reads) and writes
/// named states.
pub const FORMAT_VERSION: i64 = 4;

/// The path a run writes to until it completes: `<path>.part`.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".part");
    PathBuf::from(s)
}

pub(super) fn h5err(path: &Path, e: hdf5::Error) -> IoError {
    IoError::Hdf5 {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Opens an HDF5 file for reading, after [`heap::check`]: a damaged global heap the
/// library would loop on is an error instead.
pub(super) fn open(path: impl AsRef<Path>) -> hdf5::Result<hdf5::File> {
    let path = path.as_ref();
    heap::check(path).map_err(|m| hdf5::Error::from(m.as_str()))?;
    hdf5::File::open(path)
}

/// Opens an HDF5 file for reading and writing, after [`heap::check`].
fn open_rw(path: impl AsRef<Path>) -> hdf5::Result<hdf5::File> {
    let path = path.as_ref();
    heap::check(path).map_err(|m| hdf5::Error::from(m.as_str()))?;
    hdf5::File::open_rw(path)
}

fn text(s: &str) -> Result<VarLenUnicode, hdf5::Error> {
    s.parse::<VarLenUnicode>()
        .map_err(|e| hdf5::Error::from(e.to_string().as_str()))
}

pub(super) fn set_str(loc: &hdf5::Location, name: &str, value: &str) -> hdf5::Result<()> {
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

pub(super) fn set_i64(loc: &hdf5::Location, name: &str, value: i64) -> hdf5::Result<()> {
    if loc.attr(name).is_ok() {
        loc.delete_attr(name)?;
    }
    loc.new_attr::<i64>().create(name)?.write_scalar(&value)
}

/// Attribute that marks a checkpoint group as completely written.
pub(super) const COMPLETE: &str = "complete";

/// Whether a checkpoint group was completely written (its marker is the last write).
fn is_complete(g: &hdf5::Group) -> bool {
    g.attr(COMPLETE)
        .and_then(|a| a.read_scalar::<i64>())
        .is_ok_and(|v| v == 1)
}

/// Group names in the order of their numbers (`999999` before `1000000`; names that
/// are not numbers after them, as strings).
pub(super) fn by_number(mut names: Vec<String>) -> Vec<String> {
    names.sort_by(|a, b| match (a.parse::<u64>(), b.parse::<u64>()) {
        (Ok(x), Ok(y)) => x.cmp(&y),
        (Ok(_), Err(_)) => std::cmp::Ordering::Less,
        (Err(_), Ok(_)) => std::cmp::Ordering::Greater,
        (Err(_), Err(_)) => a.cmp(b),
    });
    names
}

/// Names of the completely written checkpoint groups of a run file, in the order of
/// their numbers (parsed: past 999999 a string sort would put a stale one last).
fn complete_checkpoints(cps: &hdf5::Group) -> hdf5::Result<Vec<String>> {
    let mut names: Vec<(u64, String)> = cps
        .member_names()?
        .into_iter()
        .filter_map(|n| Some((n.parse::<u64>().ok()?, n)))
        .collect();
    names.sort();
    Ok(names
        .into_iter()
        .map(|(_, n)| n)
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

/// The format name of a checkpoint file (see [`super::apart`]).
const CHECKPOINT_FORMAT: &str = "granhet-checkpoint";
/// The version of the checkpoint file's layout: 2 names each scalar of the state
/// (version 1 had positional vectors; both read).
const CHECKPOINT_VERSION: i64 = 2;

/// A time-series dataset of the run file: 1-D, resizable, chunked, deflated.
fn new_column(ts: &hdf5::Group, name: &str) -> hdf5::Result<hdf5::Dataset> {
    ts.new_dataset::<f64>()
        .shape(0..)
        .chunk(1024)
        .shuffle()
        .deflate(DEFLATE)
        .create(name)
}

/// Appends `rows` to the time series of the run file at `ts`, which holds `old` rows.
fn append_rows(ts: &hdf5::Group, old: usize, rows: &[Row]) -> hdf5::Result<()> {
    if rows.is_empty() {
        return Ok(());
    }
    let new = old + rows.len();
    for (c, name) in COLUMNS.iter().enumerate() {
        let ds = if ts.link_exists(name) {
            ts.dataset(name)?
        } else {
            new_column(ts, name)?
        };
        ds.resize(new)?;
        let col: Vec<f64> = rows.iter().map(|r| r[c]).collect();
        ds.write_slice(&col, old..new)?;
    }
    Ok(())
}

/// A count stored as `i64`, checked to be one.
fn count(loc: &hdf5::Location, name: &str, limit: usize) -> hdf5::Result<usize> {
    let v = get_i64(loc, name)?;
    usize::try_from(v)
        .ok()
        .filter(|&n| n <= limit)
        .ok_or_else(|| {
            hdf5::Error::from(
                format!("attribute `{name}` is {v}, not a count up to {limit}").as_str(),
            )
        })
}

/// What a run file or a checkpoint says about the run it belongs to.
#[derive(Debug, Clone, PartialEq)]
struct Identity {
    scene: String,
    seed: u64,
    /// `software_version` of the run file.
    software_version: String,
    /// `format_version` of the run file (its scene is read accordingly).
    format_version: i64,
}

impl Identity {
    /// Reads the scene, seed and the run file's versions from the attributes of `f`
    /// (the run file's own, or those a checkpoint file keeps of its run, named
    /// `software` and `format`), refusing a format this granhet does not read.
    fn read(f: &hdf5::File, software: &str, format: &str, path: &Path) -> Result<Self, IoError> {
        let e = |x: hdf5::Error| h5err(path, x);
        let id = Identity {
            scene: get_str(f, "scene").map_err(e)?,
            seed: f
                .attr("seed")
                .and_then(|a| a.read_scalar::<u64>())
                .map_err(e)?,
            software_version: get_str(f, software).map_err(e)?,
            format_version: get_i64(f, format).map_err(e)?,
        };
        check_run_format(id.format_version, path)?;
        Ok(id)
    }
}

/// A checkpoint read back, with everything needed to rebuild the run file.
struct Loaded {
    run: Identity,
    rows: Vec<Row>,
    snapshots: usize,
    checkpoints: usize,
    state: ProtocolState,
}

/// Writes the checkpoint file `target`, crash-safe.
#[allow(clippy::too_many_arguments)]
fn write_checkpoint_file(
    target: &Path,
    sync: bool,
    run: &Identity,
    rows: &[Row],
    snapshots: usize,
    checkpoints: usize,
    state: &ProtocolState,
) -> Result<(), IoError> {
    apart::write_atomic(target, sync, |f| {
        set_str(f, "format", CHECKPOINT_FORMAT)?;
        set_i64(f, "format_version", CHECKPOINT_VERSION)?;
        set_str(f, "software_version", env!("CARGO_PKG_VERSION"))?;
        set_str(f, "run_software_version", &run.software_version)?;
        set_i64(f, "run_format_version", run.format_version)?;
        set_str(f, "scene", &run.scene)?;
        f.new_attr::<u64>()
            .create("seed")?
            .write_scalar(&run.seed)?;
        set_i64(f, "step", state.sim.step as i64)?;
        set_i64(f, "timeseries_rows", rows.len() as i64)?;
        set_i64(f, "snapshots", snapshots as i64)?;
        set_i64(f, "checkpoints", checkpoints as i64)?;
        let ts = f.create_group("timeseries")?;
        for (c, name) in COLUMNS.iter().enumerate() {
            let col: Vec<f64> = rows.iter().map(|r| r[c]).collect();
            write(&ts, name, &col, 1)?;
        }
        let g = f.create_group("state")?;
        for a in to_arrays(state) {
            write_array(&g, &a)?;
        }
        set_i64(f, COMPLETE, 1)
    })
}

/// Upper bound of the counts a checkpoint may claim (rows, snapshots, checkpoints)
/// [choice]: 2^25 rows is three times what the limits of a scene allow
/// ([`crate::protocol::MAX_ROWS`] while shearing, and the settling phases), 8 GB of
/// rows; a crafted attribute cannot ask for more.
const COUNT_LIMIT: usize = 1 << 25;

/// Most elements of a per-particle or per-contact dataset read back [choice]: 256
/// values per disk of the largest specimen the scene limits allow (10 times
/// `specimen.max_particles`' default).
const ELEMENT_LIMIT: usize = 256 * 100_000_000;

/// Reads a dataset whose declared size is checked first: a damaged or crafted header
/// gets an error naming it, not an allocation of what it claims.
fn read_bounded<T: hdf5::H5Type>(ds: &hdf5::Dataset, limit: usize) -> hdf5::Result<Vec<T>> {
    let n = ds.size();
    if n > limit {
        return Err(hdf5::Error::from(
            format!(
                "dataset {} declares {n} elements, more than the {limit} a run can hold",
                ds.name()
            )
            .as_str(),
        ));
    }
    ds.read_raw::<T>()
}

/// The first `n` rows of the time series at `ts`; a column an older version did not
/// record reads as NaN, a column shorter than `n` (or, when `exact`, of another
/// length) is an error.
fn read_rows(ts: &hdf5::Group, n: usize, exact: bool, path: &Path) -> Result<Vec<Row>, IoError> {
    let e = |x: hdf5::Error| h5err(path, x);
    let mut rows = vec![[f64::NAN; COLUMNS.len()]; n];
    for (c, name) in COLUMNS.iter().enumerate() {
        if !ts.link_exists(name) {
            continue;
        }
        let col = read_bounded::<f64>(&ts.dataset(name).map_err(e)?, COUNT_LIMIT).map_err(e)?;
        if col.len() < n || (exact && col.len() != n) {
            return Err(IoError::Checkpoint(format!(
                "{}: column `{name}` has {} rows, its checkpoint says {n}",
                path.display(),
                col.len()
            )));
        }
        for (r, v) in rows.iter_mut().zip(col) {
            r[c] = v;
        }
    }
    Ok(rows)
}

/// Reads a checkpoint file, refusing what this granhet cannot continue.
/// Checks that the file `f` (at `path`) is marked complete and was written by this
/// version or an older one of the software and of its format (`what`, e.g.
/// `checkpoint version`, at most `newest`); `verb` says what the error asks a newer
/// version to do (`resume`, `load`).
pub(super) fn check_complete_and_version(
    f: &hdf5::File,
    path: &Path,
    newest: i64,
    what: &str,
    verb: &str,
) -> Result<(), IoError> {
    let e = |x: hdf5::Error| h5err(path, x);
    if !is_complete(f) {
        return Err(IoError::Checkpoint(format!(
            "{} is not marked complete",
            path.display()
        )));
    }
    let version = get_i64(f, "format_version").map_err(e)?;
    let software = get_str(f, "software_version").map_err(e)?;
    if version > newest
        || apart::compare_versions(&software, env!("CARGO_PKG_VERSION")).is_none_or(|o| o.is_gt())
    {
        return Err(IoError::Version(format!(
            "{} was written by granhet {software} ({what} {version}); this is granhet {} ({what} {newest}): {verb} it with that version or later",
            path.display(),
            env!("CARGO_PKG_VERSION"),
        )));
    }
    Ok(())
}

fn read_checkpoint_file(path: &Path) -> Result<Loaded, IoError> {
    let e = |x: hdf5::Error| h5err(path, x);
    let f = open(path).map_err(e)?;
    let format = get_str(&f, "format").map_err(e)?;
    if format != CHECKPOINT_FORMAT {
        return Err(IoError::Checkpoint(format!(
            "{} is a `{format}` file, not `{CHECKPOINT_FORMAT}`",
            path.display()
        )));
    }
    check_complete_and_version(&f, path, CHECKPOINT_VERSION, "checkpoint version", "resume")?;
    let run = Identity::read(&f, "run_software_version", "run_format_version", path)?;
    let n = count(&f, "timeseries_rows", COUNT_LIMIT).map_err(e)?;
    let ts = f.group("timeseries").map_err(e)?;
    let rows = read_rows(&ts, n, true, path)?;
    let state = from_arrays(read_arrays(&f.group("state").map_err(e)?).map_err(e)?)?;
    let step = get_i64(&f, "step").map_err(e)?;
    if step != state.sim.step as i64 {
        return Err(IoError::Checkpoint(format!(
            "{}: attribute step {step} against a state at step {}",
            path.display(),
            state.sim.step
        )));
    }
    Ok(Loaded {
        run,
        rows,
        snapshots: count(&f, "snapshots", COUNT_LIMIT).map_err(e)?,
        checkpoints: count(&f, "checkpoints", COUNT_LIMIT).map_err(e)?,
        state,
    })
}

fn check_run_format(version: i64, path: &Path) -> Result<(), IoError> {
    if (1..=FORMAT_VERSION).contains(&version) {
        Ok(())
    } else {
        Err(IoError::Version(format!(
            "{} has format version {version}; this granhet reads versions 1 to {FORMAT_VERSION}",
            path.display()
        )))
    }
}

/// The root attributes of a run file that say which run it is.
fn read_identity(part: &Path) -> Result<Identity, IoError> {
    let e = |x: hdf5::Error| h5err(part, x);
    let f = open(part).map_err(e)?;
    let format = get_str(&f, "format").map_err(e)?;
    if format != FORMAT {
        return Err(IoError::Checkpoint(format!(
            "{} is a `{format}` file, not `{FORMAT}`",
            part.display()
        )));
    }
    Identity::read(&f, "software_version", "format_version", part)
}

/// Writes the run file `part` anew (crash-safe) from a checkpoint and the snapshot
/// files of `dir`: what resume does, so a run file a kill damaged costs nothing.
fn rebuild_part(part: &Path, dir: &Path, cp: &Loaded) -> Result<(), IoError> {
    apart::write_atomic(part, true, |f| {
        set_str(f, "format", FORMAT)?;
        set_i64(f, "format_version", cp.run.format_version)?;
        set_str(f, "software_version", &cp.run.software_version)?;
        set_str(f, "scene", &cp.run.scene)?;
        f.new_attr::<u64>()
            .create("seed")?
            .write_scalar(&cp.run.seed)?;
        set_str(f, "status", "running")?;
        set_i64(f, "checkpoints", cp.checkpoints as i64)?;
        let ts = f.create_group("timeseries")?;
        for name in COLUMNS {
            new_column(&ts, name)?;
        }
        append_rows(&ts, 0, &cp.rows)?;
        let snaps = f.create_group("snapshots")?;
        // The run file being replaced, when it still opens: a second copy of every
        // snapshot it had written, for a snapshot file that cannot be read.
        let old = open(part).ok();
        for k in 0..cp.snapshots {
            let name = format!("{k:06}");
            let from_file = open(dir.join(apart::snapshot_name(k)))
                .and_then(|sf| sf.group("snapshot")?.copy_to(&snaps, &name));
            if let Err(e) = from_file {
                if snaps.link_exists(&name) {
                    snaps.unlink(&name)?;
                }
                let copied = old
                    .as_ref()
                    .ok_or_else(|| hdf5::Error::from("no readable run file"))
                    .and_then(|o| {
                        o.group(&format!("snapshots/{name}"))?
                            .copy_to(&snaps, &name)
                    });
                if copied.is_err() {
                    return Err(hdf5::Error::from(
                        format!("snapshot {k}: its file cannot be read ({e}) nor its copy in the run file")
                            .as_str(),
                    ));
                }
            }
        }
        f.create_group("checkpoints")?;
        Ok(())
    })
}

/// A run's file while it is written, with its checkpoint directory and its lock.
#[derive(Debug)]
pub struct RunWriter {
    path: PathBuf,
    part: PathBuf,
    dir: PathBuf,
    run: Identity,
    /// Every row of the run so far (each checkpoint file carries them all).
    rows: Vec<Row>,
    /// Of them, those in the run file.
    rows_written: usize,
    /// Snapshots queued for the next checkpoint.
    snapshots: Vec<(String, Snapshot)>,
    snapshots_written: usize,
    checkpoints_written: usize,
    /// Step of the newest checkpoint written or resumed from.
    last_step: Option<u64>,
    /// Step of the newest checkpoint synced to the disk, and when.
    synced_step: Option<u64>,
    last_sync: std::time::Instant,
    /// Snapshot files written since the last sync.
    unsynced: Vec<PathBuf>,
    keep: usize,
    notes: Vec<String>,
    _lock: apart::OutputLock,
}

/// Seconds between two checkpoints synced to the disk [choice]. Every checkpoint is
/// renamed into place whole, so a killed process loses nothing whatever this is; a
/// crash of the machine (power, kernel) can damage checkpoints written since the last
/// sync, which resume then sets aside for the synced one (at most this long ago,
/// plus one checkpoint interval). Measured on the small scene of `tests/cli_resume.rs`
/// checkpointed every 200 steps (186 checkpoints, one thread): 6.6 s with every
/// checkpoint synced, 4.1 to 4.8 s with one sync every 10 s, 3.3 to 3.5 s with the
/// old in-place checkpoints.
pub const SYNC_SECONDS: f64 = 10.0;

/// Checkpoints kept when the scene does not say [choice]: the newest and two before
/// it, so a damaged newest one still leaves a recent one.
pub const CHECKPOINTS_KEPT: usize = 3;

impl RunWriter {
    /// Takes the output's lock, then creates `<path>.part` with the root attributes
    /// and empty time series, and the empty checkpoint directory. Without `force` an
    /// existing `path`, `<path>.part`, XDMF sidecar or checkpoint directory is an
    /// error and nothing is touched; with it they are replaced, but never those of a
    /// run that is alive (its lock is refused, naming its pid). An output name that
    /// cannot work (its own sidecar's, a directory, a missing directory) fails
    /// before anything is written.
    pub fn create(path: &Path, scene_toml: &str, seed: u64, force: bool) -> Result<Self, IoError> {
        apart::check_output(path)?;
        let lock = apart::OutputLock::acquire(path)?;
        Self::create_locked(path, scene_toml, seed, force, lock)
    }

    /// Starts again, from its first step, a run killed before its first checkpoint
    /// (its `.part` holds the scene and seed, and nothing to resume from): what
    /// resume does then, since the run lost no work. Refused when the run wrote a
    /// checkpoint, even one now damaged (it is resumed, or its failure said), or its
    /// `.part` cannot be read (the scene is lost).
    pub fn restart(path: &Path) -> Result<(Self, String), IoError> {
        let final_path = apart::final_of(path);
        let part = partial_path(&final_path);
        let lock = apart::OutputLock::acquire(&final_path)?;
        let dir = apart::checkpoint_dir(&final_path);
        let has_checkpoint = apart::has_checkpoint_trace(&dir)
            || open(&part)
                .and_then(|f| complete_checkpoints(&f.group("checkpoints")?))
                .is_ok_and(|v| !v.is_empty());
        if has_checkpoint {
            return Err(IoError::Checkpoint(format!(
                "{} has a checkpoint; resume it instead of starting again",
                part.display()
            )));
        }
        let run = read_identity(&part)?;
        let mut w = Self::create_locked(&final_path, &run.scene, run.seed, true, lock)?;
        w.notes.push(format!(
            "{} was stopped before its first checkpoint; the run starts again from its first step",
            part.display()
        ));
        Ok((w, run.scene))
    }

    fn create_locked(
        path: &Path,
        scene_toml: &str,
        seed: u64,
        force: bool,
        lock: apart::OutputLock,
    ) -> Result<Self, IoError> {
        let part = partial_path(path);
        let sidecar = super::xdmf::sidecar_path(path);
        let dir = apart::checkpoint_dir(path);
        if !force {
            for p in [path, part.as_path(), sidecar.as_path(), dir.as_path()] {
                if p.exists() {
                    return Err(IoError::Exists {
                        path: p.display().to_string(),
                    });
                }
            }
        } else {
            if part.exists() {
                std::fs::remove_file(&part).map_err(|e| apart::create_err(&part, e))?;
            }
            if dir.exists() {
                std::fs::remove_dir_all(&dir).map_err(|e| apart::create_err(&dir, e))?;
            }
        }
        // Created new: it reports an unwritable place as the OS says it.
        std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&part)
            .map_err(|e| apart::create_err(&part, e))?;
        std::fs::create_dir(&dir).map_err(|e| apart::create_err(&dir, e))?;
        let run = Identity {
            scene: scene_toml.to_string(),
            seed,
            software_version: env!("CARGO_PKG_VERSION").to_string(),
            format_version: FORMAT_VERSION,
        };
        let file = hdf5::File::create(&part).map_err(|e| h5err(&part, e))?;
        let init = || -> hdf5::Result<()> {
            set_str(&file, "format", FORMAT)?;
            set_i64(&file, "format_version", FORMAT_VERSION)?;
            set_str(&file, "software_version", &run.software_version)?;
            set_str(&file, "scene", scene_toml)?;
            file.new_attr::<u64>().create("seed")?.write_scalar(&seed)?;
            set_str(&file, "status", "running")?;
            set_i64(&file, "checkpoints", 0)?;
            let ts = file.create_group("timeseries")?;
            for name in COLUMNS {
                new_column(&ts, name)?;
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
            dir,
            run,
            rows: Vec::new(),
            rows_written: 0,
            snapshots: Vec::new(),
            snapshots_written: 0,
            checkpoints_written: 0,
            last_step: None,
            synced_step: None,
            last_sync: std::time::Instant::now(),
            unsynced: Vec::new(),
            keep: CHECKPOINTS_KEPT,
            notes: Vec::new(),
            _lock: lock,
        })
    }

    /// Keeps the newest `n` (at least 1) checkpoint files (`output.checkpoints_kept`).
    pub fn set_checkpoints_kept(&mut self, n: usize) {
        self.keep = n.max(1);
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The path written until completion.
    pub fn partial(&self) -> &Path {
        &self.part
    }

    /// The directory of the checkpoint and snapshot files.
    pub fn checkpoint_dir(&self) -> &Path {
        &self.dir
    }

    /// The format version of the file (older than [`FORMAT_VERSION`] for a resumed
    /// file written by an earlier version).
    pub fn format_version(&self) -> i64 {
        self.run.format_version
    }

    /// What resume found and did beyond the ordinary (a run file rebuilt, a damaged
    /// checkpoint passed over, a file of an older version): one sentence each.
    pub fn notes(&self) -> &[String] {
        &self.notes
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

    /// Writes the queued snapshots to their files and a checkpoint file of `state`
    /// (both crash-safe), removes the checkpoint files beyond the newest kept, then
    /// appends the queued rows and snapshots to the run file.
    pub fn checkpoint(&mut self, state: &ProtocolState) -> Result<(), IoError> {
        self.write(state, false)
    }

    /// The last checkpoint, marks the file complete with the final state in its
    /// `/checkpoints` group, syncs it, renames it to its final name, writes the XDMF
    /// sidecar next to it and removes the checkpoint directory and the lock. Returns
    /// the sidecar's path.
    pub fn finish(mut self, state: &ProtocolState) -> Result<PathBuf, IoError> {
        self.write(state, true)?;
        std::fs::File::open(&self.part)
            .and_then(|f| f.sync_all())
            .map_err(|e| apart::create_err(&self.part, e))?;
        std::fs::rename(&self.part, &self.path).map_err(|e| apart::create_err(&self.path, e))?;
        apart::sync_dir(apart::parent_of(&self.path))?;
        let sidecar = super::xdmf::write_sidecar(&self.path)?;
        // Everything is in the complete file now.
        let _ = std::fs::remove_dir_all(&self.dir);
        Ok(sidecar)
    }

    fn write(&mut self, state: &ProtocolState, complete: bool) -> Result<(), IoError> {
        // Synced (against a crash of the machine; a killed process loses nothing
        // either way) the first, the last, and one every SYNC_SECONDS.
        let sync = complete
            || self.synced_step.is_none()
            || self.last_sync.elapsed().as_secs_f64() >= SYNC_SECONDS;
        let first = self.snapshots_written;
        for (k, (label, s)) in self.snapshots.iter().enumerate() {
            let target = self.dir.join(apart::snapshot_name(first + k));
            apart::write_atomic(&target, false, |f| {
                write_snapshot(&f.create_group("snapshot")?, label, s)
            })?;
            self.unsynced.push(target);
        }
        let snaps = first + self.snapshots.len();
        // The state of the checkpoint a run resumed from, with nothing recorded since:
        // a run killed after its final checkpoint and before its rename. It is not
        // written twice, so the file counts its checkpoints as an uninterrupted run's.
        let repeat = self.last_step == Some(state.sim.step)
            && self.snapshots.is_empty()
            && self.rows_written == self.rows.len();
        self.snapshots.clear();
        let ncp = if repeat {
            self.checkpoints_written
        } else {
            let ncp = self.checkpoints_written + 1;
            if sync {
                // The snapshots this checkpoint covers must be as durable as it is.
                for p in self.unsynced.drain(..) {
                    apart::sync_file(&p)?;
                }
            }
            let target = self.dir.join(apart::checkpoint_name(state.sim.step));
            write_checkpoint_file(&target, sync, &self.run, &self.rows, snaps, ncp, state)?;
            if sync {
                apart::sync_dir(&self.dir)?;
                self.synced_step = Some(state.sim.step);
                self.last_sync = std::time::Instant::now();
            }
            ncp
        };
        self.checkpoints_written = ncp;
        self.last_step = Some(state.sim.step);
        // The newest `keep`, and the newest synced one besides: after a crash of the
        // machine the unsynced ones may read back damaged and be set aside.
        let files = apart::checkpoint_files(&self.dir);
        for (step, p) in files.iter().take(files.len().saturating_sub(self.keep)) {
            if Some(*step) != self.synced_step {
                let _ = std::fs::remove_file(p);
            }
        }
        // The run file, in place: a kill inside this write can damage it, and resume
        // rebuilds it from the checkpoint just written.
        let part = self.part.clone();
        let file = open_rw(&part).map_err(|e| h5err(&part, e))?;
        let run = || -> hdf5::Result<()> {
            append_rows(
                &file.group("timeseries")?,
                self.rows_written,
                &self.rows[self.rows_written..],
            )?;
            let sg = file.group("snapshots")?;
            for k in first..snaps {
                let sf = open(self.dir.join(apart::snapshot_name(k)))?;
                sf.group("snapshot")?.copy_to(&sg, &format!("{k:06}"))?;
            }
            set_i64(&file, "checkpoints", ncp as i64)?;
            if complete {
                let g = file
                    .group("checkpoints")?
                    .create_group(&format!("{:06}", ncp - 1))?;
                set_i64(&g, "step", state.sim.step as i64)?;
                set_i64(&g, "timeseries_rows", self.rows.len() as i64)?;
                set_i64(&g, "snapshots", snaps as i64)?;
                for a in to_arrays(state) {
                    write_array(&g, &a)?;
                }
                set_i64(&g, COMPLETE, 1)?;
                set_str(&file, "status", "complete")?;
            }
            Ok(())
        };
        run().map_err(|e| h5err(&part, e))?;
        file.close().map_err(|e| h5err(&part, e))?;
        self.rows_written = self.rows.len();
        self.snapshots_written = snaps;
        Ok(())
    }

    /// Opens an interrupted run for resuming: `path` is the final name or the
    /// `.part` file. Takes the run's lock (a run that is alive is refused, naming its
    /// pid), then the newest checkpoint file that reads back complete, whose versions
    /// this granhet can continue and whose scene and seed are the run file's; a
    /// damaged newer one is passed over (and said so in [`RunWriter::notes`]). The
    /// run file is rebuilt from that checkpoint and the snapshot files, crash-safe,
    /// so rows and snapshots after it are cut and a damaged or missing run file is
    /// restored. A file of format version 1 or 2 (checkpoints inside the run file)
    /// is first converted: its newest complete checkpoint and its snapshots are
    /// written apart, then it continues as any other.
    pub fn resume(path: &Path) -> Result<(Self, String, ProtocolState), IoError> {
        let final_path = apart::final_of(path);
        let part = partial_path(&final_path);
        let dir = apart::checkpoint_dir(&final_path);
        let lock = apart::OutputLock::acquire(&final_path)?;
        let mut notes = Vec::new();
        if !part.exists() && final_path.exists() {
            return Err(IoError::Complete {
                path: final_path.display().to_string(),
            });
        }
        if apart::checkpoint_files(&dir).is_empty() {
            if !part.exists() {
                return Err(IoError::Create {
                    path: part.display().to_string(),
                    message: "no such file".into(),
                });
            }
            convert_in_file(&part, &dir, &mut notes)?;
        }
        apart::remove_temporaries(&dir);
        let identity = if part.exists() {
            match read_identity(&part) {
                Ok(id) => Some(id),
                Err(e @ IoError::Version(_)) => return Err(e),
                Err(e) => {
                    notes.push(format!(
                        "the run file could not be read ({e}); it is rebuilt from the checkpoint"
                    ));
                    None
                }
            }
        } else {
            notes.push(format!(
                "{} was missing; it is rebuilt from the checkpoint",
                part.display()
            ));
            None
        };
        let mut chosen = None;
        for (step, cp_path) in apart::checkpoint_files(&dir).into_iter().rev() {
            let cp = match read_checkpoint_file(&cp_path) {
                Ok(cp) => cp,
                Err(e @ IoError::Version(_)) => return Err(e),
                Err(e) => {
                    notes.push(format!(
                        "checkpoint at step {step} passed over ({e}); kept as {}",
                        apart::set_aside(&cp_path).display()
                    ));
                    continue;
                }
            };
            if let Some(id) = &identity
                && (id.scene != cp.run.scene || id.seed != cp.run.seed)
            {
                return Err(IoError::Checkpoint(format!(
                    "{} belongs to another run: its scene or seed differ from {}'s; refusing to continue one run from the other's state",
                    cp_path.display(),
                    part.display()
                )));
            }
            if let Err(e) = rebuild_part(&part, &dir, &cp) {
                notes.push(format!(
                    "checkpoint at step {step} passed over ({e}); kept as {}",
                    apart::set_aside(&cp_path).display()
                ));
                continue;
            }
            apart::sync_dir(apart::parent_of(&part))?;
            chosen = Some(cp);
            break;
        }
        let Some(cp) = chosen else {
            return Err(IoError::NoCheckpoint {
                path: part.display().to_string(),
            });
        };
        // Snapshots after the checkpoint go with the rows after it.
        for (k, p) in apart::snapshot_files(&dir) {
            if k >= cp.snapshots as u64 {
                let _ = std::fs::remove_file(p);
            }
        }
        if cp.run.software_version != env!("CARGO_PKG_VERSION") {
            notes.push(format!(
                "the run was started by granhet {} (format version {}) and continues with granhet {}",
                cp.run.software_version,
                cp.run.format_version,
                env!("CARGO_PKG_VERSION")
            ));
        }
        let scene = cp.run.scene.clone();
        let n = cp.rows.len();
        let writer = RunWriter {
            path: final_path,
            part,
            dir,
            run: cp.run,
            rows: cp.rows,
            rows_written: n,
            snapshots: Vec::new(),
            snapshots_written: cp.snapshots,
            checkpoints_written: cp.checkpoints,
            last_step: Some(cp.state.sim.step),
            // Rebuilt from it and synced: the checkpoint resumed from is durable.
            synced_step: Some(cp.state.sim.step),
            last_sync: std::time::Instant::now(),
            unsynced: Vec::new(),
            keep: CHECKPOINTS_KEPT,
            notes,
            _lock: lock,
        };
        Ok((writer, scene, cp.state))
    }
}

/// Converts a run file of format version 1 or 2, whose checkpoints are inside it:
/// its newest complete checkpoint, with the rows and snapshots it covers, is written
/// to the checkpoint directory; the file itself is left as it is (resume rebuilds it).
fn convert_in_file(part: &Path, dir: &Path, notes: &mut Vec<String>) -> Result<(), IoError> {
    let e = |x: hdf5::Error| h5err(part, x);
    let run = read_identity(part)?;
    let file = open(part).map_err(e)?;
    let cps = file.group("checkpoints").map_err(e)?;
    let names = complete_checkpoints(&cps).map_err(e)?;
    let Some(last) = names.last() else {
        return Err(IoError::NoCheckpoint {
            path: part.display().to_string(),
        });
    };
    let g = cps.group(last).map_err(e)?;
    let rows = count(&g, "timeseries_rows", COUNT_LIMIT).map_err(e)?;
    let snaps = count(&g, "snapshots", COUNT_LIMIT).map_err(e)?;
    let state = from_arrays(read_arrays(&g).map_err(e)?)?;
    let ts = file.group("timeseries").map_err(e)?;
    let table = read_rows(&ts, rows, false, part)?;
    std::fs::create_dir_all(dir).map_err(|x| apart::create_err(dir, x))?;
    let sg = file.group("snapshots").map_err(e)?;
    for k in 0..snaps {
        let src = sg.group(&format!("{k:06}")).map_err(e)?;
        apart::write_atomic(&dir.join(apart::snapshot_name(k)), true, |f| {
            src.copy_to(f, "snapshot")
        })?;
    }
    let ncp = names.len();
    write_checkpoint_file(
        &dir.join(apart::checkpoint_name(state.sim.step)),
        true,
        &run,
        &table,
        snaps,
        ncp,
        &state,
    )?;
    apart::sync_dir(dir)?;
    notes.push(format!(
        "{} keeps its checkpoints inside (format version {}); its newest, at step {}, now continues from {}",
        part.display(),
        run.format_version,
        state.sim.step,
        dir.display()
    ));
    Ok(())
}

pub(super) fn write_array(g: &hdf5::Group, a: &NamedArray) -> hdf5::Result<()> {
    match &a.values {
        Values::F64(v) => write(g, a.name, v, a.cols),
        Values::I64(v) => write(g, a.name, v, a.cols),
    }
}

pub(super) fn read_arrays(g: &hdf5::Group) -> hdf5::Result<BTreeMap<String, Values>> {
    let mut map = BTreeMap::new();
    for name in g.member_names()? {
        let ds = g.dataset(&name)?;
        let dt = ds.dtype()?;
        let values = if dt.is::<f64>() {
            Values::F64(read_bounded::<f64>(&ds, ELEMENT_LIMIT)?)
        } else {
            Values::I64(read_bounded::<i64>(&ds, ELEMENT_LIMIT)?)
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
    /// Steps of the checkpoints one can resume from or restore, in order: those
    /// kept in the checkpoint directory while the run is not complete, and the final
    /// one of a complete file (every checkpoint, for files of versions 1 and 2).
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
        let file = open(path).map_err(e)?;
        let ts = file.group("timeseries").map_err(e)?;
        let mut timeseries = BTreeMap::new();
        let rows = ts.dataset("step").map_err(e)?.size();
        for name in COLUMNS {
            // Columns a version 1 file lacks read as NaN.
            let col = if ts.link_exists(name) {
                read_bounded::<f64>(&ts.dataset(name).map_err(e)?, COUNT_LIMIT).map_err(e)?
            } else {
                vec![f64::NAN; rows]
            };
            timeseries.insert(name.to_string(), col);
        }
        let sg = file.group("snapshots").map_err(e)?;
        let names = by_number(sg.member_names().map_err(e)?);
        let mut snapshots = Vec::new();
        for n in names {
            let g = sg.group(&n).map_err(e)?;
            let pos =
                read_bounded::<f64>(&g.dataset("particles/position").map_err(e)?, ELEMENT_LIMIT)
                    .map_err(e)?;
            snapshots.push(SnapshotInfo {
                label: get_str(&g, "label").map_err(e)?,
                step: count(&g, "step", usize::MAX).map_err(e)? as u64,
                time: g.attr("time").map_err(e)?.read_scalar().map_err(e)?,
                phase: get_str(&g, "phase").map_err(e)?,
                axial_strain: g
                    .attr("axial_strain")
                    .map_err(e)?
                    .read_scalar()
                    .map_err(e)?,
                radii: read_bounded(&g.dataset("particles/radius").map_err(e)?, ELEMENT_LIMIT)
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
            checkpoint_steps.push(count(&g, "step", usize::MAX).map_err(e)? as u64);
        }
        // Those of a run still running or interrupted, kept apart.
        let dir = apart::checkpoint_dir(&apart::final_of(path));
        checkpoint_steps.extend(apart::checkpoint_files(&dir).into_iter().map(|(s, _)| s));
        checkpoint_steps.sort_unstable();
        checkpoint_steps.dedup();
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

    /// The state of the last checkpoint: the newest readable one of the checkpoint
    /// directory of a run that is not complete, else the newest in the file.
    pub fn last_state(path: &Path) -> Result<ProtocolState, IoError> {
        let dir = apart::checkpoint_dir(&apart::final_of(path));
        for (_, p) in apart::checkpoint_files(&dir).into_iter().rev() {
            if let Ok(cp) = read_checkpoint_file(&p) {
                return Ok(cp.state);
            }
        }
        let e = |x: hdf5::Error| h5err(path, x);
        let file = open(path).map_err(e)?;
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
    /// Disk–disk normal forces, N, compression positive, as
    /// [`crate::Contact::normal_force`] defines them (`-force . normal`).
    pub normal_force: Vec<f64>,
    /// Disk–disk overlaps, m.
    pub overlap: Vec<f64>,
    /// Disk–disk periodic image shifts `[sx, sy]`: `j` touches `i` as its image at
    /// `x_j + (sx Lx, sy Ly)` (zero without periodic sides, as in the biaxial test).
    pub images: Vec<[i64; 2]>,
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
        let file = open(path).map_err(e)?;
        let g = file.group(&format!("snapshots/{name}")).map_err(e)?;
        let f64s = |g: &hdf5::Group, n: &str| read_bounded::<f64>(&g.dataset(n)?, ELEMENT_LIMIT);
        let i64s = |g: &hdf5::Group, n: &str| read_bounded::<i64>(&g.dataset(n)?, ELEMENT_LIMIT);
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
        let image: Vec<[i64; 2]> = i64s(&c, "image")
            .map_err(e)?
            .chunks_exact(2)
            .map(|c| [c[0], c[1]])
            .collect();
        let m = i.len();
        let lengths = [
            j.len(),
            kind.len(),
            point.len(),
            force.len(),
            fnm.len(),
            overlap.len(),
            image.len(),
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
                d.images.push(image[k]);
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn in_file_checkpoints_are_ordered_by_number_not_as_strings() {
        let dir = std::env::temp_dir().join(format!("granhet-order-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("order.h5");
        let f = hdf5::File::create(&path).unwrap();
        let cps = f.create_group("checkpoints").unwrap();
        for name in ["999999", "1000000", "000002", "1000001"] {
            let g = cps.create_group(name).unwrap();
            if name != "1000001" {
                set_i64(&g, COMPLETE, 1).unwrap();
            }
        }
        // As strings "1000000" < "999999": the stale one would be taken as newest.
        assert_eq!(
            complete_checkpoints(&cps).unwrap(),
            ["000002", "999999", "1000000"]
        );
        drop(f);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
