//! The `granhet` command end to end: a run killed with SIGKILL leaves a readable
//! partial file with every checkpoint before the kill, `granhet resume` finishes it,
//! and the result is bitwise identical to a run that was never interrupted.

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use granhet::dem::io::{RunFile, partial_path};

#[path = "../crates/dem-core/tests/common/mod.rs"]
mod common;

const BIN: &str = env!("CARGO_BIN_EXE_granhet");

fn scene(dir: &Path) -> PathBuf {
    // About 360 disks to 3 % axial strain, a checkpoint every 1000 steps.
    let text = "seed = 7\n[specimen]\nwidth = 0.15\nheight = 0.225\n\
                [test]\nfinal_strain = 0.03\n[output]\ncheckpoint_interval = 1000\n";
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// The last checkpoint's state as bit patterns (the dem-core tests' helper).
fn bits_of_last_state(path: &Path) -> BTreeMap<&'static str, Vec<u64>> {
    common::bits(&RunFile::last_state(path).unwrap())
}

#[test]
fn killed_run_resumes_bitwise_identical() {
    let dir = std::env::temp_dir().join(format!("granhet-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = scene(&dir);
    let whole = dir.join("whole.h5");
    let killed = dir.join("killed.h5");
    let status = Command::new(BIN)
        .args([
            "run",
            scene.to_str().unwrap(),
            "-o",
            whole.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    // Kill right after checkpoint 3 is reported (stderr is not a terminal, so each
    // checkpoint is a line).
    let mut child = Command::new(BIN)
        .args([
            "run",
            scene.to_str().unwrap(),
            "-o",
            killed.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(child.stderr.take().unwrap()).lines();
    loop {
        let line = lines
            .next()
            .expect("run ended before checkpoint 3")
            .unwrap();
        if line.starts_with("checkpoint 3 ") {
            break;
        }
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let part = partial_path(&killed);
    assert!(!killed.exists() && part.exists());
    let f = RunFile::read(&part).unwrap();
    assert_eq!(f.status, "running");
    // The newest three of checkpoints 0 to 3 at least (the kill may land after a
    // fourth), kept apart from the run file while it is not complete.
    // Besides them, the newest checkpoint synced to the disk (one every 10 s: the
    // first, step 0, in a run this short) is kept too.
    let steps = &f.checkpoint_steps;
    assert!((3..=4).contains(&steps.len()), "{steps:?}");
    let newest = &steps[steps.len() - 3..];
    assert!(
        newest == [1000, 2000, 3000] || newest == [2000, 3000, 4000],
        "{steps:?}"
    );
    assert!(granhet::dem::io::checkpoint_dir(&killed).is_dir());
    // SIGKILL runs no destructor: the lock file stays, but the lock died with the
    // process, and the resume below takes it.
    assert!(granhet::dem::io::lock_path(&killed).exists());
    // Overwriting needs --force.
    let refused = Command::new(BIN)
        .args([
            "run",
            scene.to_str().unwrap(),
            "-o",
            killed.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("--force"));
    // Resume and compare with the uninterrupted run, bit for bit.
    let status = Command::new(BIN)
        .args(["resume", part.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert!(killed.exists() && !part.exists());
    assert!(dir.join("killed.xdmf").exists());
    assert!(!granhet::dem::io::checkpoint_dir(&killed).exists());
    assert!(!granhet::dem::io::lock_path(&killed).exists());
    let (a, b) = (
        RunFile::read(&whole).unwrap(),
        RunFile::read(&killed).unwrap(),
    );
    assert_eq!(a.status, "complete");
    assert_eq!(b.status, "complete");
    for (name, col) in &a.timeseries {
        let other = &b.timeseries[name];
        assert_eq!(col.len(), other.len(), "{name}");
        assert!(
            col.iter()
                .zip(other)
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "column {name} differs"
        );
    }
    // Snapshot attributes hold NaN strains before the reference state: compare bits.
    let key = |f: &RunFile| {
        f.snapshots
            .iter()
            .map(|s| {
                let pos: Vec<u64> = s.positions.iter().flatten().map(|x| x.to_bits()).collect();
                (
                    s.label.clone(),
                    s.step,
                    s.axial_strain.to_bits(),
                    pos,
                    s.contacts,
                )
            })
            .collect::<Vec<_>>()
    };
    assert!(a.snapshots.len() >= 4);
    assert_eq!(key(&a), key(&b));
    assert_eq!(bits_of_last_state(&whole), bits_of_last_state(&killed));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_live_run_keeps_its_output_and_a_sidecar_name_is_refused_up_front() {
    let dir = std::env::temp_dir().join(format!("granhet-cli-lock-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = scene(&dir);
    let out = dir.join("same.h5");
    let mut first = Command::new(BIN)
        .args(["run", scene.to_str().unwrap(), "-o", out.to_str().unwrap()])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut lines = BufReader::new(first.stderr.take().unwrap()).lines();
    loop {
        let line = lines.next().expect("run ended early").unwrap();
        if line.starts_with("checkpoint 1 ") {
            break;
        }
    }
    // The same output with another seed and --force, and a resume, while it runs.
    for args in [
        vec![
            "run",
            scene.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--seed",
            "2",
            "--force",
        ],
        vec!["resume", out.to_str().unwrap()],
    ] {
        let o = Command::new(BIN).args(&args).output().unwrap();
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("being written by another run")
                && err.contains(&format!("pid {}", first.id())),
            "{args:?}: {err}"
        );
    }
    first.kill().unwrap();
    first.wait().unwrap();
    let f = RunFile::read(&partial_path(&out)).unwrap();
    assert!(
        f.scene.contains("seed = 7"),
        "the first run's file is intact"
    );
    // An output named as its own sidecar is refused before any work.
    let xdmf = dir.join("run.xdmf");
    let o = Command::new(BIN)
        .args(["run", scene.to_str().unwrap(), "-o", xdmf.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("sidecar"), "{err}");
    assert!(!partial_path(&xdmf).exists() && !xdmf.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
