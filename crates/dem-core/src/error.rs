//! The engine's error type: every variant names what is wrong and, where it applies,
//! the particle (by its id, the index it had in the scene), the step and the time.

use std::fmt;

/// What a particle touches in a contact that an error reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Partner {
    /// Another particle, by id.
    Particle(u32),
    /// A wall, by its index in the scene's wall list.
    Wall(u32),
}

impl fmt::Display for Partner {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Partner::Particle(j) => write!(f, "particle {j}"),
            Partner::Wall(w) => write!(f, "wall {w}"),
        }
    }
}

/// Errors of scene validation and of a running simulation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DemError {
    /// A scalar scene parameter is out of its range.
    #[error("invalid parameter `{field}` = {value}: {reason}")]
    InvalidParameter {
        /// Dotted name of the parameter, e.g. `material.kn`.
        field: &'static str,
        /// The value given, as text.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// A per-particle input is invalid.
    #[error("particle {index}: invalid `{field}` = {value}: {reason}")]
    InvalidParticle {
        /// Index of the particle in the scene.
        index: usize,
        /// Which input (`position`, `radius`, `velocity`, `spin`).
        field: &'static str,
        /// The value given, as text.
        value: String,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// Per-particle arrays of different lengths.
    #[error("`{field}` has {got} entries but there are {expected} particles")]
    LengthMismatch {
        /// Which input.
        field: &'static str,
        /// Its length.
        got: usize,
        /// The number of particles.
        expected: usize,
    },
    /// A wall is invalid (zero or non-finite normal, non-finite point or velocity).
    #[error("wall {index}: invalid `{field}`: {reason}")]
    InvalidWall {
        /// Index of the wall.
        index: usize,
        /// Which input (`point`, `normal`, `velocity`).
        field: &'static str,
        /// The rule it breaks.
        reason: &'static str,
    },
    /// Two facing parallel walls have crossed: the space between them is empty.
    #[error("walls {a} and {b} cross: they face each other with a gap of {gap} m")]
    WallsCross {
        /// First wall.
        a: usize,
        /// Second wall.
        b: usize,
        /// Signed gap between them (<= 0).
        gap: f64,
    },
    /// A particle centre lies behind a wall.
    #[error("particle {index} is outside wall {wall}: its centre is {distance} m behind it")]
    ParticleOutsideWall {
        /// Particle index.
        index: usize,
        /// Wall index.
        wall: usize,
        /// How far behind the wall plane the centre is.
        distance: f64,
    },
    /// A particle centre lies outside a periodic box.
    #[error(
        "particle {index} is outside the periodic box along {axis}: {coordinate} not in [{lo}, {hi})"
    )]
    ParticleOutsideBox {
        /// Particle index.
        index: usize,
        /// `x` or `y`.
        axis: &'static str,
        /// The coordinate.
        coordinate: f64,
        /// Box lower bound.
        lo: f64,
        /// Box upper bound.
        hi: f64,
    },
    /// A contact overlaps more than the allowed fraction of the smaller radius.
    #[error(
        "step {step} (t = {time:e} s): particle {particle} and {partner} overlap by {ratio:.4} of the smaller radius, above the limit {limit}"
    )]
    ExcessiveOverlap {
        /// Step at which it was found (0 = the initial configuration).
        step: u64,
        /// Simulated time.
        time: f64,
        /// Particle id.
        particle: u32,
        /// What it overlaps.
        partner: Partner,
        /// Overlap / smaller radius.
        ratio: f64,
        /// The scene's `limits.max_overlap_ratio`.
        limit: f64,
    },
    /// A force, torque, velocity or position became NaN or infinite.
    #[error("step {step} (t = {time:e} s): non-finite {quantity} at particle {particle}")]
    NonFinite {
        /// Step at which it was found.
        step: u64,
        /// Simulated time.
        time: f64,
        /// Particle id.
        particle: u32,
        /// Which quantity.
        quantity: &'static str,
    },
    /// A fixed time step above the critical one.
    #[error(
        "step {step} (t = {time:e} s): time step {dt:e} s is above the critical {critical:e} s set by particle {particle} (mass and contact stiffness); lower dt or use the automatic time step"
    )]
    TimeStepTooLarge {
        /// Step at which it was found.
        step: u64,
        /// Simulated time.
        time: f64,
        /// The fixed time step.
        dt: f64,
        /// The critical time step sqrt(2 m / k) of the particle below.
        critical: f64,
        /// Particle id that sets the critical step.
        particle: u32,
    },
    /// The total energy grew in a scene that receives no external work.
    #[error(
        "step {step} (t = {time:e} s): total energy {energy:e} J exceeds the initial {initial:e} J by more than {tolerance} in a scene with no external work: the integration is unstable"
    )]
    EnergyGrowth {
        /// Step at which it was found.
        step: u64,
        /// Simulated time.
        time: f64,
        /// Current total energy (kinetic + elastic + dissipated).
        energy: f64,
        /// Energy at the first step.
        initial: f64,
        /// Relative tolerance (`limits.energy_growth`).
        tolerance: f64,
    },
    /// An index passed to an accessor is out of range.
    #[error("{what} index {index} out of range (there are {len})")]
    IndexOutOfRange {
        /// What kind of index.
        what: &'static str,
        /// The index.
        index: usize,
        /// How many there are.
        len: usize,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, DemError>;
