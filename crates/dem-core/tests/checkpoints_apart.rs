//! Checkpoints written apart from the run file: whatever a kill (or a full disk, or a
//! stray edit) leaves of the `.part` file and of the newest checkpoint, resume
//! rebuilds the run file from the newest complete checkpoint and the snapshot files
//! and ends with the file of a run never interrupted, bit for bit; what cannot be
//! continued is refused with the reason.

mod common;

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use common::bits;
use dem_core::io::{
    self, IoError, RunFile, SnapshotDetail, checkpoint_dir, lock_path, partial_path,
};
use dem_core::protocol::{BiaxialConfig, Phase};

fn small() -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.15;
    cfg.specimen.height = 0.225;
    cfg.test.final_strain = 0.01;
    cfg.output.checkpoint_interval = 500;
    cfg.output.snapshot_strains = vec![0.0, 0.004, 0.008];
    cfg
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("granhet-apart-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `cfg` into `path`, stopped by an interrupt at the first checkpoint past
/// `stop_strain` of axial strain (None: to the end).
fn run(cfg: &BiaxialConfig, path: &Path, stop_strain: Option<f64>) -> Result<(), IoError> {
    let (b, w) = io::start(cfg.clone(), path, true)?;
    io::drive(b, w, |b, tick| match stop_strain {
        Some(e)
            if tick.checkpoint.is_some() && b.phase() == Phase::Shear && b.axial_strain() > e =>
        {
            ControlFlow::Break(())
        }
        _ => ControlFlow::Continue(()),
    })
    .map(|_| ())
}

fn resume(path: &Path) -> Result<Vec<String>, IoError> {
    let (b, w) = io::reopen(path)?;
    let notes = w.notes().to_vec();
    io::drive(b, w, |_, _| ControlFlow::Continue(()))?;
    Ok(notes)
}

/// Two complete run files hold the same records, bit for bit.
fn assert_same_run(a: &Path, b: &Path) {
    let (fa, fb) = (RunFile::read(a).unwrap(), RunFile::read(b).unwrap());
    assert_eq!(
        fa.timeseries.keys().collect::<Vec<_>>(),
        fb.timeseries.keys().collect::<Vec<_>>()
    );
    for (k, col) in &fa.timeseries {
        let (x, y): (Vec<u64>, Vec<u64>) = (
            col.iter().map(|v| v.to_bits()).collect(),
            fb.timeseries[k].iter().map(|v| v.to_bits()).collect(),
        );
        assert_eq!(x, y, "column {k}");
    }
    // Debug text compares floats exactly and NaN (the generated snapshot's axial
    // strain) equal to NaN; the values are not printed, they are long.
    let same =
        |x: &dyn std::fmt::Debug, y: &dyn std::fmt::Debug| format!("{x:?}") == format!("{y:?}");
    assert!(same(&fa.snapshots, &fb.snapshots), "snapshots differ");
    for s in &fa.snapshots {
        assert!(
            same(
                &SnapshotDetail::read(a, &s.name).unwrap(),
                &SnapshotDetail::read(b, &s.name).unwrap()
            ),
            "snapshot {} differs",
            s.name
        );
    }
    assert_eq!(
        (&fa.scene, fa.seed, &fa.status),
        (&fb.scene, fb.seed, &fb.status)
    );
    assert_eq!(fa.checkpoint_steps, fb.checkpoint_steps);
    assert_eq!(
        bits(&RunFile::last_state(a).unwrap()),
        bits(&RunFile::last_state(b).unwrap())
    );
}

/// Copies an interrupted run (`.part` and checkpoint directory) to `to`.
fn copy_run(from: &Path, to: &Path) {
    std::fs::copy(partial_path(from), partial_path(to)).unwrap();
    let (d0, d1) = (checkpoint_dir(from), checkpoint_dir(to));
    std::fs::create_dir_all(&d1).unwrap();
    for e in std::fs::read_dir(&d0).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), d1.join(e.file_name())).unwrap();
    }
}

fn checkpoint_files(path: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(checkpoint_dir(path))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("checkpoint-")
        })
        .collect();
    v.sort();
    v
}

#[test]
fn resume_rebuilds_what_a_kill_damaged_and_ends_bitwise_uninterrupted() {
    let dir = temp("damage");
    let cfg = small();
    let whole = dir.join("whole.h5");
    run(&cfg, &whole, None).unwrap();
    // A complete file keeps only its final state; the directory and lock are gone.
    let f = RunFile::read(&whole).unwrap();
    assert_eq!(f.checkpoint_steps.len(), 1);
    assert_eq!(f.snapshots.len(), 4, "generated + 3 strains");
    assert!(!checkpoint_dir(&whole).exists() && !lock_path(&whole).exists());

    let cut = dir.join("cut.h5");
    match run(&cfg, &cut, Some(0.006)) {
        Err(IoError::Interrupted { .. }) => {}
        other => panic!("{other:?}"),
    }
    // While it lives only the newest checkpoints are kept (3 by default), and the
    // newest one synced to the disk besides them (the first, in a run this short).
    let n = checkpoint_files(&cut).len();
    assert!((3..=4).contains(&n), "{n}");
    let cut_steps = RunFile::read(&partial_path(&cut)).unwrap().checkpoint_steps;
    assert_eq!(cut_steps.len(), n);
    let every = cfg.output.checkpoint_interval;
    let newest = &cut_steps[n - 3..];
    assert!(
        newest.windows(2).all(|w| w[1] - w[0] == every),
        "{cut_steps:?}"
    );

    // Nothing damaged: the ordinary resume.
    let plain = dir.join("plain.h5");
    copy_run(&cut, &plain);
    assert!(resume(&plain).unwrap().is_empty());
    assert_same_run(&whole, &plain);

    // The run file garbled, as a kill inside its in-place update leaves it.
    let garbled = dir.join("garbled.h5");
    copy_run(&cut, &garbled);
    let mut bytes = std::fs::read(partial_path(&garbled)).unwrap();
    let n = bytes.len();
    bytes.truncate(n / 2);
    std::fs::write(partial_path(&garbled), &bytes).unwrap();
    let notes = resume(&garbled).unwrap();
    assert!(
        notes.iter().any(|n| n.contains("could not be read")),
        "{notes:?}"
    );
    assert_same_run(&whole, &garbled);

    // A snapshot file damaged: its copy in the run file takes its place.
    let bad_snap = dir.join("badsnap.h5");
    copy_run(&cut, &bad_snap);
    std::fs::write(
        checkpoint_dir(&bad_snap).join("snapshot-000001.h5"),
        b"garbage",
    )
    .unwrap();
    assert!(resume(&bad_snap).unwrap().is_empty());
    assert_same_run(&whole, &bad_snap);

    // The run file gone.
    let gone = dir.join("gone.h5");
    copy_run(&cut, &gone);
    std::fs::remove_file(partial_path(&gone)).unwrap();
    let notes = resume(&gone).unwrap();
    assert!(notes.iter().any(|n| n.contains("missing")), "{notes:?}");
    assert_same_run(&whole, &gone);

    // Killed before its first checkpoint: the .part holds the scene and seed only,
    // and the run starts again from its first step.
    let early = dir.join("early.h5");
    drop(io::RunWriter::create(&early, &io::scene_to_toml(&cfg), cfg.seed, true).unwrap());
    let notes = resume(&early).unwrap();
    assert!(
        notes.iter().any(|n| n.contains("starts again")),
        "{notes:?}"
    );
    assert_same_run(&whole, &early);

    // Killed after its final checkpoint and before the rename: resume completes it,
    // counting its checkpoints as the uninterrupted run does.
    let last = dir.join("last.h5");
    {
        let (mut b, mut w) = io::start(cfg.clone(), &last, true).unwrap();
        let record = cfg.output.record_interval;
        let every = cfg.output.checkpoint_interval;
        loop {
            let p = b.advance().unwrap();
            let step = b.simulation().step_count();
            if p.phase_changed && b.phase() == Phase::Consolidate {
                w.push_snapshot("generated".into(), b.snapshot());
            }
            if let Some(k) = p.snapshot {
                let e = b.config().output.snapshot_strains[k];
                w.push_snapshot(format!("axial strain {e}"), b.snapshot());
            }
            if p.phase_changed || p.strain_row || step.is_multiple_of(record) {
                w.push_row(b.row().unwrap());
            }
            if p.done {
                // What `finish` writes first: the final checkpoint file.
                w.checkpoint(&b.state()).unwrap();
                break;
            }
            if step.is_multiple_of(every) {
                w.checkpoint(&b.state()).unwrap();
            }
        }
    }
    assert!(resume(&last).unwrap().is_empty());
    assert_same_run(&whole, &last);
    let counts = |p: &Path| {
        let f = hdf5::File::open(p).unwrap();
        let n: i64 = f.attr("checkpoints").unwrap().read_scalar().unwrap();
        (n, f.group("checkpoints").unwrap().member_names().unwrap())
    };
    assert_eq!(counts(&whole), counts(&last));

    // The newest checkpoint damaged (a full disk, a bad sector): the one before it,
    // and the rows after it are computed again to the same bits. A `.tmp` left by a
    // kill during a checkpoint write is ignored and removed.
    let bad_cp = dir.join("badcp.h5");
    copy_run(&cut, &bad_cp);
    let newest = checkpoint_files(&bad_cp).pop().unwrap();
    std::fs::write(&newest, b"not an HDF5 file").unwrap();
    let tmp = checkpoint_dir(&bad_cp).join("checkpoint-000000999999.h5.tmp");
    std::fs::write(&tmp, b"half written").unwrap();
    let notes = resume(&bad_cp).unwrap();
    assert!(notes.iter().any(|n| n.contains("passed over")), "{notes:?}");
    assert!(!tmp.exists());
    assert_same_run(&whole, &bad_cp);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn what_cannot_be_continued_is_refused_with_the_reason() {
    let dir = temp("refuse");
    let cfg = small();
    let a = dir.join("a.h5");
    match run(&cfg, &a, Some(0.0)) {
        Err(IoError::Interrupted { .. }) => {}
        other => panic!("{other:?}"),
    }
    // Another run's checkpoints in this run's directory.
    let mut other_cfg = cfg.clone();
    other_cfg.seed = 2;
    let b = dir.join("b.h5");
    match run(&other_cfg, &b, Some(0.0)) {
        Err(IoError::Interrupted { .. }) => {}
        other => panic!("{other:?}"),
    }
    let mixed = dir.join("mixed.h5");
    copy_run(&a, &mixed);
    for p in checkpoint_files(&mixed) {
        std::fs::remove_file(p).unwrap();
    }
    for p in checkpoint_files(&b) {
        std::fs::copy(&p, checkpoint_dir(&mixed).join(p.file_name().unwrap())).unwrap();
    }
    match io::reopen(&mixed) {
        Err(e @ IoError::Checkpoint(_)) => assert!(e.to_string().contains("another run"), "{e}"),
        other => panic!("{other:?}"),
    }
    // A checkpoint written by a newer granhet.
    let newer = dir.join("newer.h5");
    copy_run(&a, &newer);
    for p in checkpoint_files(&newer) {
        let f = hdf5::File::open_rw(&p).unwrap();
        f.delete_attr("software_version").unwrap();
        f.new_attr::<hdf5::types::VarLenUnicode>()
            .create("software_version")
            .unwrap()
            .write_scalar(&"99.0.0".parse::<hdf5::types::VarLenUnicode>().unwrap())
            .unwrap();
    }
    match io::reopen(&newer) {
        Err(e @ IoError::Version(_)) => assert!(e.to_string().contains("99.0.0"), "{e}"),
        other => panic!("{other:?}"),
    }
    // A run file of a newer format.
    let future = dir.join("future.h5");
    copy_run(&a, &future);
    {
        let f = hdf5::File::open_rw(partial_path(&future)).unwrap();
        f.delete_attr("format_version").unwrap();
        f.new_attr::<i64>()
            .create("format_version")
            .unwrap()
            .write_scalar(&99)
            .unwrap();
    }
    match io::reopen(&future) {
        Err(e @ IoError::Version(_)) => assert!(e.to_string().contains("99"), "{e}"),
        other => panic!("{other:?}"),
    }
    // A checkpoint whose header declares an array of 2^40 values (a crafted or
    // damaged file): refused before any allocation of what it claims.
    let huge = dir.join("huge.h5");
    copy_run(&a, &huge);
    let newest = checkpoint_files(&huge).pop().unwrap();
    {
        let f = hdf5::File::open_rw(&newest).unwrap();
        let g = f.group("state").unwrap();
        g.unlink("pos").unwrap();
        g.new_dataset::<f64>()
            .chunk(1 << 16)
            .shape(1usize << 40)
            .create("pos")
            .unwrap();
    }
    let (_, w) = io::reopen(&huge).unwrap();
    assert!(
        w.notes()
            .iter()
            .any(|n| n.contains("declares 1099511627776 elements")),
        "{:?}",
        w.notes()
    );
    drop(w);
    // Every checkpoint damaged: nothing to resume from, said so.
    let none = dir.join("none.h5");
    copy_run(&a, &none);
    for p in checkpoint_files(&none) {
        std::fs::write(p, b"x").unwrap();
    }
    match io::reopen(&none) {
        Err(IoError::NoCheckpoint { .. }) => {}
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
