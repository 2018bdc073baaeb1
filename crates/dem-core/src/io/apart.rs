//! What a run writes beside its `.part` file so that a kill at any instant loses
//! nothing: checkpoints and snapshots in files of their own, and the lock a run holds
//! on its output for its whole life.
//!
//! `<output>.checkpoints/` holds
//! - `checkpoint-<step>.h5`: the state, every time-series row so far, the scene and
//!   seed of the run, and how many rows and snapshots of the run file it covers;
//! - `snapshot-<index>.h5`: each snapshot once, in the group `snapshot`.
//!
//! Each file is written under a `.tmp` name, synced, renamed and its directory synced,
//! so a file under its final name is always complete: a kill during a write leaves a
//! `.tmp` file and the previous files as they were. The newest
//! `output.checkpoints_kept` checkpoints are kept, the snapshots until the run
//! completes. The `.part` file itself is updated in place (a kill inside that write
//! can damage it: HDF5 has no atomic update), and resume rebuilds it from the newest
//! complete checkpoint and the snapshot files, so its damage costs nothing. Names are
//! parsed as numbers, never sorted as strings.

use std::fs::{File, OpenOptions};
use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::IoError;

/// The directory of a run's checkpoints and snapshot files: `<output>.checkpoints`
/// beside the output (`output` is the final name, not the `.part`).
pub fn checkpoint_dir(output: &Path) -> PathBuf {
    suffixed(output, ".checkpoints")
}

/// The lock file of a run's output: `<output>.lock`, holding the pid of the process
/// that runs it.
pub fn lock_path(output: &Path) -> PathBuf {
    suffixed(output, ".lock")
}

fn suffixed(path: &Path, suffix: &str) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}

/// The final name of a run given its final name or its `.part` file.
pub(super) fn final_of(path: &Path) -> PathBuf {
    match path.to_str().and_then(|s| s.strip_suffix(".part")) {
        Some(stem) => PathBuf::from(stem),
        None => path.to_path_buf(),
    }
}

pub(super) fn create_err(path: &Path, e: impl std::fmt::Display) -> IoError {
    IoError::Create {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

/// Name of the checkpoint file of `step`.
pub(super) fn checkpoint_name(step: u64) -> String {
    format!("checkpoint-{step:012}.h5")
}

/// Name of the snapshot file of `index`.
pub(super) fn snapshot_name(index: usize) -> String {
    format!("snapshot-{index:06}.h5")
}

/// `prefix-<number>.h5` files of `dir`, by number (parsed, so `1000000` follows
/// `999999`); other names, `.tmp` files among them, are left out.
fn numbered(dir: &Path, prefix: &str) -> Vec<(u64, PathBuf)> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut v: Vec<(u64, PathBuf)> = entries
        .filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let n = name.strip_prefix(prefix)?.strip_suffix(".h5")?;
            let k = n.parse::<u64>().ok()?;
            Some((k, e.path()))
        })
        .collect();
    v.sort();
    v
}

/// The checkpoint files of `dir` by step, oldest first.
pub(super) fn checkpoint_files(dir: &Path) -> Vec<(u64, PathBuf)> {
    numbered(dir, "checkpoint-")
}

/// The snapshot files of `dir` by index.
pub(super) fn snapshot_files(dir: &Path) -> Vec<(u64, PathBuf)> {
    numbered(dir, "snapshot-")
}

/// Whether `dir` holds a checkpoint, complete or set aside as damaged (a `.tmp` one,
/// cut by a kill during the first write, does not count).
pub(super) fn has_checkpoint_trace(dir: &Path) -> bool {
    std::fs::read_dir(dir).is_ok_and(|entries| {
        entries.filter_map(Result::ok).any(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.starts_with("checkpoint-") && !name.ends_with(".tmp")
        })
    })
}

/// Removes the `.tmp` files a kill left in `dir`.
pub(super) fn remove_temporaries(dir: &Path) {
    if let Ok(entries) = std::fs::read_dir(dir) {
        for e in entries.filter_map(Result::ok) {
            if e.file_name().to_string_lossy().ends_with(".tmp") {
                let _ = std::fs::remove_file(e.path());
            }
        }
    }
}

/// Renames a damaged file to `<name>.damaged`, out of the numbered files (it is never
/// deleted: what could not be read may still be of use to its owner), and returns the
/// new name.
pub(super) fn set_aside(path: &Path) -> PathBuf {
    let to = suffixed(path, ".damaged");
    match std::fs::rename(path, &to) {
        Ok(()) => to,
        Err(_) => path.to_path_buf(),
    }
}

/// Syncs a directory, so a rename in it survives a crash of the machine.
pub(super) fn sync_dir(dir: &Path) -> Result<(), IoError> {
    #[cfg(unix)]
    {
        File::open(dir)
            .and_then(|d| d.sync_all())
            .map_err(|e| create_err(dir, e))?;
    }
    #[cfg(not(unix))]
    let _ = dir;
    Ok(())
}

/// Writes the HDF5 file `target` by `fill`, crash-safe: under `<target>.tmp`, closed,
/// synced (when `sync`) and renamed to `target`. A rename is atomic for every reader
/// and survives the process being killed at any instant; surviving a crash of the
/// machine also needs the data synced before it and the directory after it
/// ([`sync_dir`], called by the caller once after its renames).
pub(super) fn write_atomic(
    target: &Path,
    sync: bool,
    fill: impl FnOnce(&hdf5::File) -> hdf5::Result<()>,
) -> Result<(), IoError> {
    let tmp = suffixed(target, ".tmp");
    let h5 = |e: hdf5::Error| IoError::Hdf5 {
        path: tmp.display().to_string(),
        message: e.to_string(),
    };
    let _ = std::fs::remove_file(&tmp);
    let file = hdf5::File::create(&tmp).map_err(h5)?;
    let filled = fill(&file);
    let closed = file.close();
    if let Err(e) = filled.and(closed) {
        let _ = std::fs::remove_file(&tmp);
        return Err(h5(e));
    }
    if sync {
        sync_file(&tmp)?;
    }
    std::fs::rename(&tmp, target).map_err(|e| create_err(target, e))
}

/// Syncs a file's data to the disk.
pub(super) fn sync_file(path: &Path) -> Result<(), IoError> {
    File::open(path)
        .and_then(|f| f.sync_all())
        .map_err(|e| create_err(path, e))
}

/// The directory a path is in (`.` for a bare name).
pub(super) fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// An exclusive lock on a run's output, held from before the run's first write to
/// after its last. The lock is the operating system's (`flock` on Linux) on
/// `<output>.lock`, so it is released when the process ends however it ends, and a
/// lock file left by a killed run is no obstacle; the file holds the holder's pid for
/// the message of whoever is refused. Dropping it removes the file (while still
/// holding the lock; a process that opened the old file then finds it is not the one
/// at the path and tries again).
#[derive(Debug)]
pub(super) struct OutputLock {
    path: PathBuf,
    _file: File,
}

impl OutputLock {
    /// Takes the lock of `output` (its final name), or fails with
    /// [`IoError::Locked`] naming the pid of the run that holds it.
    pub(super) fn acquire(output: &Path) -> Result<OutputLock, IoError> {
        let path = lock_path(output);
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(|e| create_err(&path, e))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(std::fs::TryLockError::WouldBlock) => {
                    let holder = std::fs::read_to_string(&path).unwrap_or_default();
                    return Err(IoError::Locked {
                        path: output.display().to_string(),
                        pid: holder.trim().parse().ok(),
                    });
                }
                Err(std::fs::TryLockError::Error(e)) => return Err(create_err(&path, e)),
            }
            if !same_file(&file, &path) {
                // Its holder removed it after we opened it: lock the one at the path.
                continue;
            }
            file.set_len(0)
                .and_then(|()| write!(file, "{}", std::process::id()))
                .and_then(|()| file.flush())
                .map_err(|e| create_err(&path, e))?;
            return Ok(OutputLock { path, _file: file });
        }
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        // Removed while locked; the lock goes with the handle, closed after this.
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(unix)]
fn same_file(file: &File, path: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (file.metadata(), std::fs::metadata(path)) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(_file: &File, path: &Path) -> bool {
    path.exists()
}

/// Checks, before anything runs, that `output` can be a run's output: not a
/// directory or a dangling link, in a directory that exists, not named `.part`, and
/// not the name of its own XDMF sidecar (compared without case, since some file
/// systems ignore it), which the finished run would write over it.
pub(super) fn check_output(output: &Path) -> Result<(), IoError> {
    let bad = |message: String| IoError::BadOutput {
        path: output.display().to_string(),
        message,
    };
    let name = output.to_string_lossy();
    if name.is_empty() {
        return Err(bad("the output name is empty".into()));
    }
    if name.to_ascii_lowercase().ends_with(".part") {
        return Err(bad(
            "`.part` is the name a run has until it completes; name the output without it".into(),
        ));
    }
    let sidecar = super::xdmf::sidecar_path(output);
    if sidecar.to_string_lossy().to_ascii_lowercase() == name.to_ascii_lowercase() {
        return Err(bad(format!(
            "the XDMF sidecar of a run named so is {} itself, which would be written over the HDF5 file; name the output .h5",
            sidecar.display()
        )));
    }
    if output.is_dir() {
        return Err(bad("it is a directory".into()));
    }
    if let Ok(m) = std::fs::symlink_metadata(output)
        && m.file_type().is_symlink()
        && !output.exists()
    {
        return Err(bad("it is a symbolic link to nothing".into()));
    }
    let parent = parent_of(output);
    if !parent.is_dir() {
        return Err(bad(format!(
            "its directory {} does not exist",
            parent.display()
        )));
    }
    Ok(())
}

/// Compares two `major.minor.patch` versions; `None` when either does not parse.
pub(super) fn compare_versions(a: &str, b: &str) -> Option<std::cmp::Ordering> {
    let parse = |s: &str| -> Option<Vec<u64>> {
        s.split(['.', '-', '+'])
            .take(3)
            .map(|p| p.parse().ok())
            .collect()
    };
    Some(parse(a)?.cmp(&parse(b)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbered_files_sort_by_number_and_skip_other_names() {
        let dir = std::env::temp_dir().join(format!("granhet-numbered-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for name in [
            "checkpoint-999999.h5",
            "checkpoint-1000000.h5",
            "checkpoint-000000000002.h5",
            "checkpoint-000000000005.h5.tmp",
            "checkpoint-000000000007.h5.damaged",
            "checkpoint-x.h5",
            "snapshot-000001.h5",
        ] {
            std::fs::write(dir.join(name), b"").unwrap();
        }
        let steps: Vec<u64> = checkpoint_files(&dir).into_iter().map(|(s, _)| s).collect();
        assert_eq!(steps, [2, 999_999, 1_000_000]);
        assert_eq!(snapshot_files(&dir).len(), 1);
        remove_temporaries(&dir);
        assert!(!dir.join("checkpoint-000000000005.h5.tmp").exists());
        assert!(dir.join("checkpoint-000000000007.h5.damaged").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn versions_compare_by_number() {
        use std::cmp::Ordering::*;
        assert_eq!(compare_versions("0.1.0", "0.1.0"), Some(Equal));
        assert_eq!(compare_versions("0.10.0", "0.9.3"), Some(Greater));
        assert_eq!(compare_versions("0.1.0", "1.0.0-rc1"), Some(Less));
        assert_eq!(compare_versions("x", "0.1.0"), None);
    }
}
