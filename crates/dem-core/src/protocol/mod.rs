//! Experiments built on the engine: specimen generation (random placement and
//! expansion, perturbed hexagonal lattices) and the servo-controlled biaxial test of
//! SPEC section 2.

mod biaxial;
mod config;
mod specimen;

pub use biaxial::{
    BOTTOM, Biaxial, COLUMNS, LEFT, Phase, Progress, ProtocolState, RIGHT, Reference, Row,
    RowValues, Snapshot, TOP,
};
pub use config::{
    Accuracy, BYTES_PER_PARTICLE, BiaxialConfig, DampingFrame, HEXAGONAL_SOLID_FRACTION,
    MAX_PLACEMENT_FRACTION, MAX_ROWS, MAX_SNAPSHOTS, MIN_CHECKPOINT_INTERVAL, MaterialConfig,
    OutputConfig, SpecimenConfig, SpecimenKind, TestConfig, UnknownAccuracy,
};
pub use specimen::{Placement, place, porosity, take_given};

use crate::DemError;

/// Errors of an experiment: bad parameters (named by their TOML key), a specimen that
/// cannot be made, a phase that does not settle, or the engine's own errors.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProtocolError {
    /// A parameter is out of its range.
    #[error("invalid parameter `{field}` = {value}: {reason}")]
    InvalidParameter {
        /// Dotted TOML key, e.g. `test.confining_stress`.
        field: &'static str,
        /// The value given, as text.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// Random placement could not find room for a disk.
    #[error(
        "random placement stalled: disk {placed} of {wanted} found no free position in {attempts} draws; lower specimen.initial_radius_factor or raise specimen.porosity"
    )]
    Placement {
        /// Disks placed.
        placed: usize,
        /// Disks wanted.
        wanted: usize,
        /// Draws tried for the next one.
        attempts: u64,
    },
    /// A settling phase did not reach its criterion within `test.max_phase_steps`.
    #[error(
        "phase `{phase}` did not settle within {steps} steps: unbalanced-force ratio {ratio:.3e}, wall stresses {stresses:?} Pa (see test.equilibrium_ratio, test.stress_tolerance, test.max_phase_steps)"
    )]
    NotInEquilibrium {
        /// The phase.
        phase: &'static str,
        /// Steps taken in it.
        steps: u64,
        /// The last unbalanced-force ratio.
        ratio: f64,
        /// The last wall stresses (bottom, top, left, right).
        stresses: [f64; 4],
    },
    /// What the parameters imply is beyond a documented limit (memory, steps, rows);
    /// `field` names the limit's key, which can be raised.
    #[error("`{field}`: {message}")]
    Limit {
        /// Dotted TOML key of the limit, e.g. `specimen.max_particles`.
        field: &'static str,
        /// What the scene implies, against the limit, and what to change.
        message: String,
    },
    /// The engine stopped.
    #[error(transparent)]
    Dem(#[from] DemError),
}
