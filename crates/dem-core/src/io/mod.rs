//! Files: experiments as TOML scenes, the HDF5 file of a run (time series, snapshots,
//! checkpoints) with its XDMF sidecar, and the checkpoint state as named arrays.

mod apart;
mod file;
mod heap;
pub mod lammps;
mod run;
mod simfile;
pub mod state;
mod xdmf;

pub use apart::{checkpoint_dir, lock_path};
pub use file::{
    CHECKPOINTS_KEPT, FORMAT, FORMAT_VERSION, RunFile, RunWriter, SnapshotDetail, SnapshotInfo,
    partial_path, phase_name,
};
pub use run::{RunSummary, Tick, drive, reopen, start, start_given};
pub use simfile::{
    SERVO_COLUMNS, SIMULATION_FORMAT, SIMULATION_VERSION, load_simulation, save_simulation,
};
pub use xdmf::{sidecar_path, write_sidecar};

use crate::protocol::{BiaxialConfig, ProtocolError};

/// Errors of scenes and files.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IoError {
    /// A scene file is malformed, has an unknown key, a wrong type or a bad value.
    #[error("{source_name}{}{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default(), key.as_ref().map(|k| format!(", key `{k}`")).unwrap_or_default())]
    Scene {
        /// The file (or `<preset>`).
        source_name: String,
        /// 1-based line of the offending key, when known.
        line: Option<usize>,
        /// Dotted key, when known.
        key: Option<String>,
        /// What is wrong.
        message: String,
    },
    /// The output exists and overwriting was not asked for.
    #[error("{path} exists; refusing to overwrite it (use --force)")]
    Exists {
        /// The path.
        path: String,
    },
    /// A file cannot be created, renamed or found.
    #[error("cannot write {path}: {message}")]
    Create {
        /// The path.
        path: String,
        /// The system's message.
        message: String,
    },
    /// The HDF5 library failed.
    #[error("HDF5 error in {path}: {message}")]
    Hdf5 {
        /// The file.
        path: String,
        /// The library's message.
        message: String,
    },
    /// The output is held by a run that is alive.
    #[error("{path} is being written by another run{}; refusing to touch it (wait for it, or stop it and `granhet resume` it)", pid.map(|p| format!(" (pid {p})")).unwrap_or_default())]
    Locked {
        /// The output (its final name).
        path: String,
        /// The process holding the lock, when its lock file says.
        pid: Option<u32>,
    },
    /// The output's name or place cannot work; found before the run starts.
    #[error("cannot write a run to {path}: {message}")]
    BadOutput {
        /// The path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A file of a format or software version this granhet cannot continue.
    #[error("{0}")]
    Version(String),
    /// A checkpoint is incomplete or inconsistent.
    #[error("bad checkpoint: {0}")]
    Checkpoint(String),
    /// A file to resume holds no checkpoint.
    #[error("{path} holds no checkpoint to resume from")]
    NoCheckpoint {
        /// The path.
        path: String,
    },
    /// The run was stopped by its observer (a user's interrupt) after a checkpoint.
    #[error(
        "interrupted at step {step}; {path} holds every record so far and resumes from this step"
    )]
    Interrupted {
        /// The `.part` file.
        path: String,
        /// The step of the final checkpoint.
        step: u64,
    },
    /// Resume was asked for a run that is complete.
    #[error("{path} is a complete run; there is nothing to resume")]
    Complete {
        /// The path.
        path: String,
    },
    /// The experiment failed.
    #[error(transparent)]
    Protocol(#[from] ProtocolError),
}

/// 1-based line of byte `offset` in `text`.
fn line_of(text: &str, offset: usize) -> usize {
    text[..offset.min(text.len())].matches('\n').count() + 1
}

/// The innermost dotted key whose key or value span contains `offset`.
fn key_at(table: &toml::de::DeTable<'_>, offset: usize, prefix: &str) -> Option<String> {
    for (k, v) in table.iter() {
        let name = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        let (ks, vs) = (k.span(), v.span());
        let inside = ks.contains(&offset) || vs.contains(&offset);
        if let Some(t) = v.get_ref().as_table()
            && let Some(inner) = key_at(t, offset, &name)
        {
            return Some(inner);
        }
        if inside {
            return Some(name);
        }
    }
    None
}

/// Span start of the dotted `key`.
fn key_span(table: &toml::de::DeTable<'_>, key: &str) -> Option<usize> {
    let mut t = table;
    let parts: Vec<&str> = key.split('.').collect();
    for (n, part) in parts.iter().enumerate() {
        let (k, v) = t.iter().find(|(k, _)| k.get_ref() == part)?;
        if n + 1 == parts.len() {
            return Some(k.span().start);
        }
        t = v.get_ref().as_table()?;
    }
    None
}

/// The first key (in the file's order) of the top-level table `table` that fails to
/// read by itself, and its error. An error inside a table whose keys serde reads
/// through `flatten` (`[material]`, the scene's [`crate::scene::Material`] and
/// [`crate::scene::Damping`] side by side; `[test]`) carries the span of the table,
/// not of the key; this finds the key. None when `table` is not a table, when the
/// table fails even empty (it is itself the error, e.g. a misspelled table name), or
/// when no key fails alone. A nested table (`[material.rolling]`) is the key found.
fn failing_key(text: &str, doc: &toml::de::DeTable<'_>, table: &str) -> Option<(String, String)> {
    let scene: toml::Table = toml::from_str(text).ok()?;
    let keys = scene.get(table)?.as_table()?;
    let with = |entries: toml::Table| {
        toml::Table::from_iter([(table.to_string(), toml::Value::Table(entries))])
            .try_into::<BiaxialConfig>()
    };
    with(toml::Table::new()).ok()?;
    let mut in_order: Vec<(&String, &toml::Value)> = keys.iter().collect();
    in_order.sort_by_key(|(k, _)| key_span(doc, &format!("{table}.{k}")).unwrap_or(usize::MAX));
    in_order.into_iter().find_map(|(k, v)| {
        with(toml::Table::from_iter([(k.clone(), v.clone())]))
            .err()
            .map(|e| (format!("{table}.{k}"), e.message().to_string()))
    })
}

/// Parses and validates a scene. `source_name` names it in errors. An unknown key, a
/// wrong type or an out-of-range value is an error naming the key and its line.
pub fn parse_scene(text: &str, source_name: &str) -> Result<BiaxialConfig, IoError> {
    let scene_err = |line, key, message| IoError::Scene {
        source_name: source_name.to_string(),
        line,
        key,
        message,
    };
    let doc = toml::de::DeTable::parse(text).map_err(|e| {
        let line = e.span().map(|s| line_of(text, s.start));
        scene_err(line, None, e.message().to_string())
    })?;
    let cfg: BiaxialConfig = toml::from_str(text).map_err(|e| {
        let (line, key) = match e.span() {
            Some(s) => (
                Some(line_of(text, s.start)),
                key_at(doc.get_ref(), s.start, ""),
            ),
            None => (None, None),
        };
        if let Some((k, message)) = key
            .as_deref()
            .and_then(|t| failing_key(text, doc.get_ref(), t))
        {
            let line = key_span(doc.get_ref(), &k).map(|o| line_of(text, o));
            return scene_err(line, Some(k), message);
        }
        scene_err(line, key, e.message().to_string())
    })?;
    cfg.validate().map_err(|e| {
        let key = match &e {
            ProtocolError::InvalidParameter { field, .. } | ProtocolError::Limit { field, .. } => {
                Some(field.to_string())
            }
            _ => None,
        };
        let line = key
            .as_deref()
            .and_then(|k| key_span(doc.get_ref(), k))
            .map(|o| line_of(text, o));
        scene_err(line, key, e.to_string())
    })?;
    Ok(cfg)
}

/// Largest scene file read, bytes [choice]: a scene is a page of keys; 16 MiB holds
/// any list of snapshot strains, and `granhet run /dev/zero` stops here instead of
/// filling the memory.
pub const MAX_SCENE_BYTES: u64 = 16 << 20;

/// Reads a scene's text, at most [`MAX_SCENE_BYTES`].
pub fn read_scene_text(path: &std::path::Path) -> Result<String, IoError> {
    use std::io::Read as _;
    let failed = |message: String| IoError::Scene {
        source_name: path.display().to_string(),
        line: None,
        key: None,
        message,
    };
    let file = std::fs::File::open(path).map_err(|e| failed(e.to_string()))?;
    let mut bytes = Vec::new();
    file.take(MAX_SCENE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| failed(e.to_string()))?;
    if bytes.len() as u64 > MAX_SCENE_BYTES {
        return Err(failed(format!(
            "larger than {} MiB; a scene is a TOML file of keys",
            MAX_SCENE_BYTES >> 20
        )));
    }
    String::from_utf8(bytes).map_err(|e| failed(format!("not UTF-8 text: {e}")))
}

/// Reads and parses a scene file.
pub fn load_scene(path: &std::path::Path) -> Result<BiaxialConfig, IoError> {
    let text = read_scene_text(path)?;
    parse_scene(&text, &path.display().to_string())
}

/// The scene as TOML text (what a run's file stores; it parses back to the same
/// configuration, floats included).
pub fn scene_to_toml(cfg: &BiaxialConfig) -> String {
    // Serialising plain structs of numbers, strings and arrays cannot fail.
    toml::to_string(cfg).unwrap_or_default()
}

/// Sets scene keys from `KEY=VALUE` strings (`granhet --set`, the `overrides` of
/// `pygranhet.biaxial`; `test.shear_damping=0.1`,
/// `test.shear_damping_frame=absolute`): each value is read as a TOML value, or as a
/// string when it is not one, and the result is checked as a scene is, its errors
/// naming the key.
pub fn apply_sets(cfg: BiaxialConfig, sets: &[String]) -> Result<BiaxialConfig, IoError> {
    if sets.is_empty() {
        return Ok(cfg);
    }
    let failed = |key: Option<String>, message: String| IoError::Scene {
        source_name: "--set".to_string(),
        line: None,
        key,
        message,
    };
    let mut table: toml::Table =
        toml::from_str(&scene_to_toml(&cfg)).map_err(|e| failed(None, e.message().to_string()))?;
    for arg in sets {
        let Some((key, value)) = arg.split_once('=') else {
            return Err(failed(
                None,
                format!("`{arg}` is not KEY=VALUE (for instance test.shear_damping=0.1)"),
            ));
        };
        let key = key.trim();
        let value = value.trim();
        if key == "accuracy" {
            // The preset fills other keys when a scene is read; set here, on a scene
            // whose keys are all filled already, it would be stored and not applied.
            return Err(failed(
                Some(key.to_string()),
                "the accuracy preset is not a key to set: pass --accuracy (the command) \
                 or accuracy= (Python), which fill the preset's keys"
                    .to_string(),
            ));
        }
        let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(value.to_string()));
        let mut parts: Vec<&str> = key.split('.').collect();
        let last = parts
            .pop()
            .filter(|k| !k.is_empty())
            .ok_or_else(|| failed(Some(key.to_string()), "empty key".to_string()))?;
        let mut at = &mut table;
        for p in parts {
            at = at
                .entry(p.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .ok_or_else(|| failed(Some(key.to_string()), format!("`{p}` is not a table")))?;
        }
        at.insert(last.to_string(), parsed);
    }
    let text = toml::to_string(&table).map_err(|e| failed(None, e.to_string()))?;
    let cfg = parse_scene(&text, "--set")?;
    cfg.validate().map_err(|e| failed(None, e.to_string()))?;
    Ok(cfg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_accuracy_preset_is_refused_as_a_set_key_naming_the_option() {
        let e = apply_sets(BiaxialConfig::default(), &["accuracy=fast".to_string()])
            .expect_err("accuracy=fast would be stored and not applied");
        let msg = e.to_string();
        assert!(
            msg.contains("accuracy") && msg.contains("--accuracy"),
            "{msg}"
        );
        // Other keys still set.
        let c = apply_sets(
            BiaxialConfig::default(),
            &["test.shear_damping=0.2".to_string()],
        )
        .unwrap();
        assert_eq!(c.test.shear_damping, 0.2);
    }
}
