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
    // Checkpoints 0 to 3 at least (the kill may land after a fourth).
    assert!(f.checkpoint_steps.len() >= 4, "{:?}", f.checkpoint_steps);
    assert_eq!(&f.checkpoint_steps[..4], &[0, 1000, 2000, 3000]);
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
