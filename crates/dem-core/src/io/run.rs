//! Running an experiment into its file: time-series rows every
//! `output.record_interval` steps and at each phase change, snapshots when due (and
//! one of the generated specimen), a checkpoint at the start and every
//! `output.checkpoint_interval` steps, the final checkpoint, rename and sidecar at the
//! end. A resumed run passes through exactly the same sequence from its checkpoint.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use crate::protocol::{Biaxial, Phase, Placement, SpecimenKind};

use super::{IoError, RunFile, RunWriter, parse_scene, scene_to_toml};

/// What [`drive`] reports to its observer after each step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tick {
    /// A checkpoint was written at this step (its index).
    pub checkpoint: Option<usize>,
}

/// Summary of a finished run, read back from its file.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// The HDF5 file.
    pub path: PathBuf,
    /// The XDMF sidecar.
    pub sidecar: PathBuf,
    /// Steps of the whole run.
    pub steps: u64,
    /// Particles.
    pub particles: usize,
    /// Largest recorded deviator during shearing, Pa.
    pub peak_q: f64,
    /// Axial strain at it.
    pub peak_strain: f64,
    /// Volumetric strain at the end (compression positive).
    pub final_volumetric_strain: f64,
    /// Axial strain at the end.
    pub final_axial_strain: f64,
    /// Median over the shearing past 0.5 % axial strain of `(q - q_interior) /
    /// q_interior`, the platens' deviator against the interior's (SPEC section 2,
    /// item 3 a); NaN for a file without the column or without such rows.
    pub wall_interior_gap: f64,
    /// Mean and largest overlap / d at the start of shearing (NaN without them).
    pub overlap: [f64; 2],
}

/// Starts a new run of `cfg` into `path`: the file is created before any work, so an
/// existing output (without `force`) or an unwritable place fails first.
pub fn start(
    cfg: crate::protocol::BiaxialConfig,
    path: &Path,
    force: bool,
) -> Result<(Biaxial, RunWriter), IoError> {
    start_with(cfg, None, path, force)
}

/// Starts a new run of the caller's packing `placed` (with `cfg`, both as
/// [`crate::protocol::take_given`] made them) into `path`, as [`start`] does. The
/// packing is stored as the snapshot `given` and in the first checkpoint.
pub fn start_given(
    cfg: crate::protocol::BiaxialConfig,
    placed: Placement,
    path: &Path,
    force: bool,
) -> Result<(Biaxial, RunWriter), IoError> {
    start_with(cfg, Some(placed), path, force)
}

fn start_with(
    cfg: crate::protocol::BiaxialConfig,
    placed: Option<Placement>,
    path: &Path,
    force: bool,
) -> Result<(Biaxial, RunWriter), IoError> {
    cfg.validate()?;
    let toml = scene_to_toml(&cfg);
    let mut writer = RunWriter::create(path, &toml, cfg.seed, force)?;
    writer.set_checkpoints_kept(cfg.output.checkpoints_kept);
    let given = placed.is_some();
    let made = match placed {
        Some(p) => Biaxial::with_packing(cfg, p),
        None => Biaxial::new(cfg),
    };
    if given && let Ok(b) = &made {
        writer.push_snapshot("given".into(), b.snapshot());
    }
    let b = match made {
        Ok(b) => b,
        Err(e) => {
            let _ = std::fs::remove_file(writer.partial());
            let _ = std::fs::remove_dir_all(writer.checkpoint_dir());
            return Err(e.into());
        }
    };
    begin(b, writer)
}

/// The first row and checkpoint of a run at its first step.
fn begin(b: Biaxial, mut writer: RunWriter) -> Result<(Biaxial, RunWriter), IoError> {
    writer.push_row(b.row()?);
    writer.checkpoint(&b.state())?;
    Ok((b, writer))
}

/// Reopens an interrupted run (its final name or its `.part` file). A run killed
/// before its first checkpoint lost no work: it starts again from its first step,
/// with the scene and seed of its `.part`, to the bits an uninterrupted run has.
pub fn reopen(path: &Path) -> Result<(Biaxial, RunWriter), IoError> {
    let (mut writer, toml, state) = match RunWriter::resume(path) {
        Ok(r) => r,
        Err(no @ IoError::NoCheckpoint { .. }) => {
            let Ok((mut writer, toml)) = RunWriter::restart(path) else {
                return Err(no);
            };
            let cfg = parse_scene(&toml, "scene stored in the file")?;
            if cfg.specimen.kind == SpecimenKind::Given {
                // Its disks came from the caller and are stored only from the first
                // checkpoint on: there is nothing to start again from.
                return Err(no);
            }
            writer.set_checkpoints_kept(cfg.output.checkpoints_kept);
            return begin(Biaxial::new(cfg)?, writer);
        }
        Err(e) => return Err(e),
    };
    let mut cfg = parse_scene(&toml, "scene stored in the file")?;
    writer.set_checkpoints_kept(cfg.output.checkpoints_kept);
    if writer.format_version() < 2 {
        // Written before the shearing had keys of its own: it continues as it began.
        cfg.legacy_shearing();
    }
    if !has_test_key(&toml, "consolidation_inertial_number") {
        // Written before the consolidation had a rate of its own: its servo cap was
        // the shearing's rate times the height, and it continues so.
        cfg.legacy_consolidation();
    }
    let b = Biaxial::resume(cfg, state)?;
    Ok((b, writer))
}

/// Whether a stored scene gives `[test] key` (a file's scene is the full
/// configuration of the software that wrote it, so a key it lacks did not exist then).
fn has_test_key(toml: &str, key: &str) -> bool {
    toml.parse::<toml::Table>()
        .ok()
        .and_then(|t| t.get("test")?.as_table()?.get(key).cloned())
        .is_some()
}

/// Runs to the end, calling `observe` after every step. When `observe` breaks (a
/// user's interrupt), a checkpoint of the current state is written and the run stops
/// with [`IoError::Interrupted`]: the `.part` file holds everything recorded so far
/// and `granhet resume` continues it bit for bit.
pub fn drive(
    mut b: Biaxial,
    mut w: RunWriter,
    mut observe: impl FnMut(&Biaxial, Tick) -> ControlFlow<()>,
) -> Result<RunSummary, IoError> {
    let record = b.config().output.record_interval;
    let every = b.config().output.checkpoint_interval;
    if b.is_done() {
        // Resumed from the final checkpoint (killed before the rename): everything is
        // recorded; only the completion is left.
        let n = b.simulation().len();
        let path = w.path().to_path_buf();
        let sidecar = w.finish(&b.state())?;
        let _ = observe(&b, Tick { checkpoint: None });
        return summarize(&path, sidecar, n);
    }
    loop {
        let p = b.advance()?;
        let step = b.simulation().step_count();
        if p.phase_changed && b.phase() == Phase::Consolidate {
            w.push_snapshot("generated".into(), b.snapshot());
        }
        if let Some(k) = p.snapshot {
            let e = b.config().output.snapshot_strains[k];
            w.push_snapshot(format!("axial strain {e}"), b.snapshot());
        }
        if p.phase_changed || p.strain_row || step.is_multiple_of(record) {
            w.push_row(b.row()?);
        }
        if p.done {
            let n = b.simulation().len();
            let path = w.path().to_path_buf();
            let sidecar = w.finish(&b.state())?;
            let _ = observe(&b, Tick { checkpoint: None });
            return summarize(&path, sidecar, n);
        }
        let mut tick = Tick { checkpoint: None };
        if step.is_multiple_of(every) {
            w.checkpoint(&b.state())?;
            tick.checkpoint = Some(w.checkpoints() - 1);
        }
        if observe(&b, tick).is_break() {
            if tick.checkpoint.is_none() {
                w.checkpoint(&b.state())?;
            }
            return Err(IoError::Interrupted {
                path: w.partial().display().to_string(),
                step,
            });
        }
    }
}

fn summarize(path: &Path, sidecar: PathBuf, particles: usize) -> Result<RunSummary, IoError> {
    let f = RunFile::read(path)?;
    let col = |n: &str| f.timeseries.get(n).cloned().unwrap_or_default();
    let (phase, q, ea, ev, step) = (
        col("phase"),
        col("q"),
        col("axial_strain"),
        col("volumetric_strain"),
        col("step"),
    );
    let shear = Phase::Shear.code() as f64;
    let done = Phase::Done.code() as f64;
    let mut peak = (f64::NAN, f64::NAN);
    for k in 0..q.len() {
        if (phase[k] == shear || phase[k] == done) && (peak.0.is_nan() || q[k] > peak.0) {
            peak = (q[k], ea[k]);
        }
    }
    let qi = col("q_interior");
    let mut gaps: Vec<f64> = (0..q.len().min(qi.len()))
        .filter(|&k| phase[k] == shear && ea[k] > 0.005)
        .map(|k| (q[k] - qi[k]) / qi[k])
        .filter(|g| g.is_finite())
        .collect();
    gaps.sort_by(f64::total_cmp);
    let gap = gaps.get(gaps.len() / 2).copied().unwrap_or(f64::NAN);
    let (om, ox) = (col("overlap_mean"), col("overlap_max"));
    let start = (0..phase.len()).find(|&k| phase[k] == shear);
    let overlap = start.map_or([f64::NAN; 2], |k| {
        [
            om.get(k).copied().unwrap_or(f64::NAN),
            ox.get(k).copied().unwrap_or(f64::NAN),
        ]
    });
    Ok(RunSummary {
        path: path.to_path_buf(),
        sidecar,
        steps: step.last().map_or(0, |&s| s as u64),
        particles,
        peak_q: peak.0,
        peak_strain: peak.1,
        final_volumetric_strain: ev.last().copied().unwrap_or(f64::NAN),
        final_axial_strain: ea.last().copied().unwrap_or(f64::NAN),
        wall_interior_gap: gap,
        overlap,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::BiaxialConfig;

    #[test]
    fn a_stored_scene_tells_which_test_keys_it_gives() {
        let text = crate::io::scene_to_toml(&BiaxialConfig::default());
        assert!(has_test_key(&text, "consolidation_inertial_number"));
        assert!(has_test_key(&text, "inertial_number"));
        // A scene of a version without the key, and keys outside [test].
        let old: String = text
            .lines()
            .filter(|l| !l.starts_with("consolidation_inertial_number"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert!(!has_test_key(&old, "consolidation_inertial_number"));
        assert!(!has_test_key(
            "[material]\nconsolidation_inertial_number = 1\n",
            "consolidation_inertial_number"
        ));
        assert!(!has_test_key("not toml [", "inertial_number"));
    }
}
