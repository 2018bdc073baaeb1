//! A [`Simulation`]'s full state in a file of its own, to stop and carry on later
//! bit for bit (PFC's `save` / `restore`).
//!
//! Layout (format `granhet-simulation`, version 2): root attributes `format`,
//! `format_version`, `software_version`, `particles`, `step`, `complete`; the group
//! `state` with the datasets of a run's checkpoint that hold a simulation
//! ([`super::state::sim_arrays`]: particles, walls, contact lists with their
//! tangential history, each scalar named after its field: `dt`, `step`,
//! `energy.kinetic_translation`, ...); the dataset `servos`, one row of
//! [`SERVO_COLUMNS`] per servo-controlled wall. The file is written under a
//! temporary name, synced and renamed, so a kill leaves the old file or the new one.

use std::path::Path;

use crate::Simulation;
use crate::control::{Load, Span, WallControl, WallServo};

use super::file::{
    COMPLETE, check_complete_and_version, get_str, h5err, open, read_arrays, set_i64, set_str,
    write_array,
};
use super::state::{sim_arrays, sim_from_arrays};
use super::{FORMAT, IoError, RunFile, apart};

/// The format name in the root attribute `format`.
pub const SIMULATION_FORMAT: &str = "granhet-simulation";
/// The format version in the root attribute `format_version`: 2 names each scalar
/// of the state; version 1 (positional vectors) still loads.
pub const SIMULATION_VERSION: i64 = 2;
/// The columns of the `servos` dataset: the wall; the load's kind (0 a force, 1 a
/// stress over a fixed length, 2 a stress over the span between two walls); the
/// target (N or Pa); the length (m) or the first wall of the span; the span's second
/// wall (else 0); the servo's alpha, speed cap (m/s) and integral time (steps); the
/// integral term's speed (m/s).
pub const SERVO_COLUMNS: [&str; 9] = [
    "wall",
    "load_kind",
    "target",
    "span_a",
    "span_b",
    "alpha",
    "max_speed",
    "integral_steps",
    "integral",
];

fn servo_row(c: &WallControl) -> [f64; 9] {
    let (kind, target, a, b) = match c.load {
        Load::Force(f) => (0.0, f, 0.0, 0.0),
        Load::Stress {
            stress,
            span: Span::Fixed(l),
        } => (1.0, stress, l, 0.0),
        Load::Stress {
            stress,
            span: Span::Between(a, b),
        } => (2.0, stress, a as f64, b as f64),
    };
    [
        c.wall as f64,
        kind,
        target,
        a,
        b,
        c.servo.alpha,
        c.servo.max_speed,
        c.servo.integral_steps,
        c.integral,
    ]
}

fn index(v: f64, what: &str) -> Result<usize, IoError> {
    if v.is_finite() && v >= 0.0 && v.fract() == 0.0 && v < u32::MAX as f64 {
        Ok(v as usize)
    } else {
        Err(IoError::Checkpoint(format!(
            "dataset `servos`: {what} {v} is not a wall index"
        )))
    }
}

fn servo_from(r: &[f64]) -> Result<WallControl, IoError> {
    let load = match r[1] {
        0.0 => Load::Force(r[2]),
        1.0 => Load::Stress {
            stress: r[2],
            span: Span::Fixed(r[3]),
        },
        2.0 => Load::Stress {
            stress: r[2],
            span: Span::Between(index(r[3], "span_a")?, index(r[4], "span_b")?),
        },
        k => {
            return Err(IoError::Checkpoint(format!(
                "dataset `servos`: load kind {k}; 0, 1 or 2 expected"
            )));
        }
    };
    Ok(WallControl {
        wall: index(r[0], "wall")?,
        load,
        servo: WallServo {
            alpha: r[5],
            max_speed: r[6],
            integral_steps: r[7],
        },
        integral: r[8],
    })
}

/// Saves `sim` and its wall servos `controls` to `path`; an existing file is kept
/// unless `force` ([`IoError::Exists`]).
pub fn save_simulation(
    path: &Path,
    sim: &Simulation,
    controls: &[WallControl],
    force: bool,
) -> Result<(), IoError> {
    if path.is_dir() {
        return Err(IoError::BadOutput {
            path: path.display().to_string(),
            message: "it is a directory".into(),
        });
    }
    if !force && path.exists() {
        return Err(IoError::Exists {
            path: path.display().to_string(),
        });
    }
    let state = sim.state();
    let servos: Vec<f64> = controls.iter().flat_map(servo_row).collect();
    apart::write_atomic(path, true, |f| {
        set_str(f, "format", SIMULATION_FORMAT)?;
        set_i64(f, "format_version", SIMULATION_VERSION)?;
        set_str(f, "software_version", env!("CARGO_PKG_VERSION"))?;
        set_i64(f, "particles", state.pos.len() as i64)?;
        set_i64(f, "step", state.step as i64)?;
        let g = f.create_group("state")?;
        for a in sim_arrays(&state) {
            write_array(&g, &a)?;
        }
        f.new_dataset::<f64>()
            .shape([controls.len(), SERVO_COLUMNS.len()])
            .create("servos")?
            .write_raw(&servos)?;
        set_i64(f, COMPLETE, 1)
    })?;
    apart::sync_dir(apart::parent_of(path))
}

/// Loads a simulation saved by [`save_simulation`] with its servos, bit for bit; or
/// the last state of a run's file (a biaxial run: its walls, without servos).
pub fn load_simulation(path: &Path) -> Result<(Simulation, Vec<WallControl>), IoError> {
    let e = |x: hdf5::Error| h5err(path, x);
    if !path.exists() {
        return Err(IoError::Checkpoint(format!(
            "{} does not exist",
            path.display()
        )));
    }
    let f = open(path).map_err(e)?;
    let format = get_str(&f, "format").map_err(|_| {
        IoError::Checkpoint(format!(
            "{} is not a granhet file (no `format` attribute)",
            path.display()
        ))
    })?;
    if format == FORMAT {
        drop(f);
        let state = RunFile::last_state(path)?;
        let sim = Simulation::from_state(state.sim).map_err(|x| IoError::Protocol(x.into()))?;
        return Ok((sim, Vec::new()));
    }
    if format != SIMULATION_FORMAT {
        return Err(IoError::Checkpoint(format!(
            "{} is a `{format}` file, not a saved simulation (`{SIMULATION_FORMAT}`) or a run (`{FORMAT}`)",
            path.display()
        )));
    }
    check_complete_and_version(&f, path, SIMULATION_VERSION, "simulation format", "load")?;
    let state = sim_from_arrays(read_arrays(&f.group("state").map_err(e)?).map_err(e)?)?;
    let ds = f.dataset("servos").map_err(e)?;
    let shape = ds.shape();
    if shape.len() != 2 || shape[1] != SERVO_COLUMNS.len() || shape[0] > state.walls.len() {
        return Err(IoError::Checkpoint(format!(
            "{}: dataset `servos` has shape {shape:?}; (at most one per wall, {})",
            path.display(),
            SERVO_COLUMNS.len()
        )));
    }
    let raw: Vec<f64> = ds.read_raw().map_err(e)?;
    let sim = Simulation::from_state(state).map_err(|x| IoError::Protocol(x.into()))?;
    let mut controls = Vec::new();
    for r in raw.chunks_exact(SERVO_COLUMNS.len()) {
        let c = servo_from(r)?;
        if controls.iter().any(|o: &WallControl| o.wall == c.wall) {
            return Err(IoError::Checkpoint(format!(
                "{}: dataset `servos` holds wall {} twice",
                path.display(),
                c.wall
            )));
        }
        c.check(&sim)
            .map_err(|x| IoError::Checkpoint(format!("{}: servo: {x}", path.display())))?;
        controls.push(c);
    }
    Ok((sim, controls))
}
