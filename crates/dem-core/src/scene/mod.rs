//! What a simulation is made of: particles, material, boundaries, damping, time step,
//! and the physics the scene declares. Every parameter is documented with its unit,
//! its default and the reason for it, and is validated by [`Scene::validate`].

mod lattice;
mod validate;

pub(crate) use validate::validate_model;

pub use lattice::{
    HexLattice, dense_periodic_packing, hexagonal_lattice, periodic_hex_packing, perturb,
};

/// Contact law coefficients and the solid's density (SPEC section 2, Eq. 2).
///
/// Under the default [`ContactModel::Hertz`], Eq. 2 is
/// `F = sqrt(delta) sqrt(R*) (kn delta n - ks DeltaS_t)`, the form of LAMMPS
/// `pair_style gran/hertz/history`, so `kn` and `ks` carry pressure units (Pa). Under
/// [`ContactModel::Linear`] they are spring stiffnesses, N/m.
///
/// A biaxial scene's `[material]` table holds these keys by their field names, beside
/// the [`Damping`] keys and `time_step_factor` (see
/// [`crate::protocol::MaterialConfig`]); a key left out takes the default here.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Material {
    /// Normal coefficient: of Eq. 2, Pa (Hertz), or the normal spring, N/m (linear).
    /// Default 5e9 Pa, the paper's value.
    pub kn: f64,
    /// Tangential coefficient, in the units of `kn`. Default 5e8, the paper's value.
    pub ks: f64,
    /// Particle–particle Coulomb friction coefficient. Default 0.3, the paper's value.
    pub friction: f64,
    /// Particle–wall friction coefficient. Default 0: smooth platens, the usual choice
    /// for biaxial tests (the paper is silent).
    pub wall_friction: f64,
    /// Solid density, kg/m^3. Default 2650 (quartz; the paper is silent).
    pub density: f64,
    /// Out-of-plane thickness of the disks, m. Default 1 m, the PFC2D and LAMMPS-2D
    /// convention: it sets masses and turns forces per unit length into stresses.
    pub thickness: f64,
    /// Lever arms and history increment of frictional contacts. Default
    /// [`ContactConvention::Granhet`]; [`ContactConvention::Lammps`] reproduces LAMMPS
    /// `pair_style gran/hertz/history` to rounding (the golden tests).
    pub contact_convention: ContactConvention,
    /// The normal contact model. Default [`ContactModel::Hertz`], the paper's.
    pub model: ContactModel,
    /// Rolling resistance at every frictional contact. Default `None`: disks roll
    /// freely, as in the paper.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rolling: Option<RollingResistance>,
}

/// The normal contact model, and with it the tangential spring's stiffness law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactModel {
    /// Hertz, in the form of LAMMPS `gran/hertz/history` (SPEC Eq. 2): normal force
    /// `kn sqrt(R*) delta^1.5`, tangential stiffness `ks sqrt(delta R*)` (`kn`, `ks`
    /// in Pa), viscous normal damping `damping.viscous_normal`.
    #[default]
    Hertz,
    /// PFC's linear model (LAMMPS `gran/hooke/history`): normal force `kn delta`,
    /// tangential stiffness `ks` (both N/m), normal and shear dashpots of critical
    /// damping ratios `damping.normal_ratio` and `damping.shear_ratio`
    /// (`c = 2 beta sqrt(m* k)`; the shear dashpot acts also while the spring slides,
    /// PFC's default mode). The Coulomb limit is `friction |F_n|` with the normal
    /// dashpot's force included, as for Hertz and in LAMMPS (PFC caps on the spring's
    /// normal force alone).
    Linear,
}

/// Rolling resistance, LAMMPS `rolling sds` in 2D: the relative rolling velocity
/// `v_r = R* (w_i - w_j)` (against a wall `r w`) stretches a spring of `stiffness`
/// beside a dashpot of `damping`; their force is capped at `friction |F_n|` and acts
/// with lever arm `R*` as opposite torques on the two disks. It acts at disk–disk
/// contacts and at contacts with walls that have friction.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RollingResistance {
    /// Rolling spring stiffness `k_roll`, N/m (> 0).
    pub stiffness: f64,
    /// Rolling dashpot `gamma_roll`, N s/m (>= 0). Default 0 in scene files.
    #[serde(default)]
    pub damping: f64,
    /// Rolling friction coefficient `mu_roll` (>= 0): the rolling force is at most
    /// `mu_roll |F_n|`, so the torque at most `mu_roll R* |F_n|`.
    pub friction: f64,
}

/// How a frictional contact measures its lever arms and integrates its tangential
/// history. The two conventions differ by O(delta / r) in the spin terms and torques
/// and by one step's increment at the start of a run; frictionless contacts are the
/// same under both.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ContactConvention {
    /// The tangential force acts at the contact point, the middle of the overlap:
    /// the spin terms of the relative velocity and the torques use `r_i - delta/2`
    /// from each centre (SPEC section 2: "torque on each disk from `F_t` at its
    /// contact point"). The history adds `v_t dt` with `dt` the coming step, also at
    /// the first evaluation of a run (where it counts the scene's initial velocities
    /// over one step).
    #[default]
    Granhet,
    /// LAMMPS `pair gran/hertz/history`: the lever arms are the full radii `r_i`,
    /// `r_j` (`wr = (r_i w_i + r_j w_j) / r`, `torque_i -= r_i tor`), and the history
    /// adds `v_t dt` with `dt` the step that brought the positions to this evaluation,
    /// so nothing at a run's first evaluation (LAMMPS does not update the history
    /// during its setup force call). Both codes add the increment first and then
    /// remove the component along the current normal. Walls take the full radius
    /// too, as LAMMPS's `fix wall/gran` does (the golden tests cover disk pairs only).
    /// For LAMMPS to match it also needs a disk's moment of inertia
    /// (`fix nve/sphere disc`) and the disks' masses (see [`crate::io::lammps`]).
    Lammps,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            kn: 5e9,
            ks: 5e8,
            friction: 0.3,
            wall_friction: 0.0,
            density: 2650.0,
            thickness: 1.0,
            contact_convention: ContactConvention::Granhet,
            model: ContactModel::Hertz,
            rolling: None,
        }
    }
}

impl Material {
    /// Mass of a disk of radius `r`, kg: `rho * pi * r^2 * t`.
    pub fn mass(&self, r: f64) -> f64 {
        self.density * std::f64::consts::PI * r * r * self.thickness
    }

    /// Moment of inertia of a disk of radius `r` about its axis, kg m^2: `m r^2 / 2`.
    pub fn inertia(&self, r: f64) -> f64 {
        0.5 * self.mass(r) * r * r
    }
}

/// Damping (the paper is silent; SPEC section 2).
///
/// In a biaxial scene's `[material]` table the fields are the keys `local_damping`,
/// `viscous_damping`, `normal_damping_ratio` and `shear_damping_ratio` (the serde
/// names), beside the [`Material`] keys.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct Damping {
    /// Local non-viscous (Cundall) damping coefficient alpha in [0, 1):
    /// `F_i <- F_i - alpha |F_i| sign(v_i)` per component, and the same on the moment.
    /// Default 0.7, the PFC default for quasi-static problems.
    #[serde(rename = "local_damping")]
    pub local: f64,
    /// Viscous normal damping gamma_n, 1/(m s) (LAMMPS `gran/hertz/history` form):
    /// the normal force gets `- sqrt(delta R*) m_eff gamma_n v_n`. Default 0 (off).
    /// Hertz only.
    #[serde(rename = "viscous_damping")]
    pub viscous_normal: f64,
    /// Critical damping ratio of the linear model's normal dashpot, `beta_n >= 0`
    /// (PFC's `dp_nratio`). Default 0 (off). Linear model only.
    #[serde(rename = "normal_damping_ratio")]
    pub normal_ratio: f64,
    /// Critical damping ratio of the linear model's shear dashpot, `beta_s >= 0`
    /// (PFC's `dp_sratio`). Default 0 (off). Linear model only.
    #[serde(rename = "shear_damping_ratio")]
    pub shear_ratio: f64,
}

/// The names the damping parameters go by in error messages: a scene's fields
/// ([`DampingKeys::SCENE`], `damping.local`) or a biaxial scene's keys
/// ([`DampingKeys::CONFIG`], `material.local_damping`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DampingKeys {
    /// Name of [`Damping::local`].
    pub local: &'static str,
    /// Name of [`Damping::viscous_normal`].
    pub viscous_normal: &'static str,
    /// Name of [`Damping::normal_ratio`].
    pub normal_ratio: &'static str,
    /// Name of [`Damping::shear_ratio`].
    pub shear_ratio: &'static str,
}

impl DampingKeys {
    /// A [`Scene`]'s field names.
    pub const SCENE: DampingKeys = DampingKeys {
        local: "damping.local",
        viscous_normal: "damping.viscous_normal",
        normal_ratio: "damping.normal_ratio",
        shear_ratio: "damping.shear_ratio",
    };
    /// A biaxial scene's keys (`[material]`).
    pub const CONFIG: DampingKeys = DampingKeys {
        local: "material.local_damping",
        viscous_normal: "material.viscous_damping",
        normal_ratio: "material.normal_damping_ratio",
        shear_ratio: "material.shear_damping_ratio",
    };
}

impl Default for Damping {
    fn default() -> Self {
        Damping {
            local: 0.7,
            viscous_normal: 0.0,
            normal_ratio: 0.0,
            shear_ratio: 0.0,
        }
    }
}

impl Damping {
    /// No damping at all: an elastic scene then conserves energy.
    pub fn none() -> Self {
        Damping {
            local: 0.0,
            ..Damping::default()
        }
    }
}

/// How the time step is chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// `dt = factor * min_p sqrt(m_p / k_p)`, with `k_p` the sum of the particle's
    /// contact tangent stiffnesses `1.5 kn sqrt(R* delta)` (SPEC section 2). Each
    /// contact's overlap is taken as the one it reaches if its current closing kinetic
    /// energy is absorbed elastically, so the step is ready before an impact peaks.
    /// Before any contact exists the overlap at `reference_pressure` (Pa) is used, or,
    /// when that is not given, an overlap of 1 % of the radius [choice].
    Auto {
        /// Fraction of `sqrt(m/k)`, in (0, 1]. Default 0.2 [choice]: about 20 steps per
        /// Hertzian contact period at the peak overlap.
        factor: f64,
        /// Expected confining pressure, Pa, for the estimate before contacts exist.
        reference_pressure: Option<f64>,
    },
    /// A fixed step, s. It is checked against the critical step every
    /// `dt_check_interval` steps; above it the run stops with
    /// [`crate::DemError::TimeStepTooLarge`].
    Fixed(f64),
}

impl Default for TimeStep {
    fn default() -> Self {
        TimeStep::Auto {
            factor: 0.2,
            reference_pressure: None,
        }
    }
}

impl TimeStep {
    /// Automatic step with the given factor and no reference pressure.
    pub fn auto(factor: f64) -> Self {
        TimeStep::Auto {
            factor,
            reference_pressure: None,
        }
    }
}

/// A rigid straight wall: the line through `point` with unit `normal` pointing into
/// the domain (particles live on the side the normal points to). It moves at its own
/// `velocity` and touches disks through the same contact law with `R* = r`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wall {
    /// A point of the wall line, m.
    pub point: [f64; 2],
    /// Normal pointing into the domain; normalised at validation.
    pub normal: [f64; 2],
    /// Velocity, m/s.
    pub velocity: [f64; 2],
}

impl Wall {
    /// A wall at rest.
    pub fn new(point: [f64; 2], normal: [f64; 2]) -> Self {
        Wall {
            point,
            normal,
            velocity: [0.0, 0.0],
        }
    }

    /// The four walls of the box `[x0, x1] x [y0, y1]`, in the order bottom, top,
    /// left, right.
    pub fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> [Wall; 4] {
        [
            Wall::new([x0, y0], [0.0, 1.0]),
            Wall::new([x0, y1], [0.0, -1.0]),
            Wall::new([x0, y0], [1.0, 0.0]),
            Wall::new([x1, y0], [-1.0, 0.0]),
        ]
    }
}

/// Periodic sides: for each axis either `None` or the interval `[lo, hi)` that wraps.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Periodic {
    /// Periodic interval along x, m.
    pub x: Option<[f64; 2]>,
    /// Periodic interval along y, m.
    pub y: Option<[f64; 2]>,
}

/// The physics a scene declares. The contact loop is specialised to it: a scene
/// without friction keeps no tangential history and computes no torque, a scene
/// without rotation integrates no spins.
///
/// [`Physics::required_by`] derives the least the other parameters need; a scene may
/// declare more (for instance friction on with `mu = 0`, which runs the general
/// kernel), never less.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Physics {
    /// Tangential springs with Coulomb sliding (needs `ks > 0` and `friction > 0`).
    pub friction: bool,
    /// Disk spins and torques.
    pub rotation: bool,
    /// Dashpots in the contact law (Hertz's viscous normal damping, the linear
    /// model's normal and shear dashpots; the rolling dashpot comes with rolling).
    pub viscous_damping: bool,
    /// Rolling resistance at the contacts (needs `material.rolling`, friction and
    /// rotation).
    pub rolling: bool,
    /// Energy bookkeeping: kinetic, elastic, dissipated and external work, checked
    /// for growth in scenes without external work.
    pub track_energy: bool,
}

/// Safety limits that stop a run that blows up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Largest allowed overlap as a fraction of the smaller radius. Default 1.0
    /// [choice]: past it a disk's centre has reached its neighbour's surface, which no
    /// physical packing does; the paper's preset reaches about 0.1.
    pub max_overlap_ratio: f64,
    /// Largest relative growth of the total energy in a scene with no external work
    /// (checked only with energy tracking). Default 0.05 [choice]: far above the
    /// integration error at the default step (about 1e-4), far below a blow-up.
    pub energy_growth: f64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_overlap_ratio: 1.0,
            energy_growth: 0.05,
        }
    }
}

/// Broadphase and time-step bookkeeping.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbor {
    /// Verlet skin, m. `None` takes 0.1 of the mean particle diameter [choice]: the
    /// list is rebuilt when some particle (or wall) has moved half of it. LAMMPS
    /// uses 0.001 m for SI granular scenes, the same for `r = 0.005 m`.
    pub skin: Option<f64>,
    /// Re-sort particles along a Morton curve every this many list rebuilds (0 never).
    /// Default 10 [choice]: keeps neighbours close in memory at negligible cost.
    pub sort_interval: u32,
    /// Re-evaluate the automatic time step (or check a fixed one) every this many
    /// steps, and at each rebuild. Default 10 [choice]; overlaps change by a few
    /// percent in 10 steps at the default factor.
    pub dt_check_interval: u32,
}

impl Default for Neighbor {
    fn default() -> Self {
        Neighbor {
            skin: None,
            sort_interval: 10,
            dt_check_interval: 10,
        }
    }
}

/// A complete scene: everything a [`crate::Simulation`] needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Disk centres, m.
    pub positions: Vec<[f64; 2]>,
    /// Disk radii, m.
    pub radii: Vec<f64>,
    /// Initial velocities at t = 0, m/s (empty: all zero).
    pub velocities: Vec<[f64; 2]>,
    /// Initial spins, rad/s (empty: all zero).
    pub spins: Vec<f64>,
    /// Contact law and density.
    pub material: Material,
    /// Damping.
    pub damping: Damping,
    /// Time step choice.
    pub time_step: TimeStep,
    /// Gravity, m/s^2. Default zero (the paper's biaxial test has none).
    pub gravity: [f64; 2],
    /// Rigid walls.
    pub walls: Vec<Wall>,
    /// Periodic sides.
    pub periodic: Periodic,
    /// Declared physics; `None` derives it with [`Physics::required_by`] (rotation on).
    pub physics: Option<Physics>,
    /// Safety limits.
    pub limits: Limits,
    /// Broadphase and time-step bookkeeping.
    pub neighbor: Neighbor,
    /// Seed of every random choice the run makes; part of every output file.
    pub seed: u64,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            positions: Vec::new(),
            radii: Vec::new(),
            velocities: Vec::new(),
            spins: Vec::new(),
            material: Material::default(),
            damping: Damping::default(),
            time_step: TimeStep::default(),
            gravity: [0.0, 0.0],
            walls: Vec::new(),
            periodic: Periodic::default(),
            physics: None,
            limits: Limits::default(),
            neighbor: Neighbor::default(),
            seed: 1,
        }
    }
}

impl Physics {
    /// The least physics the scene's parameters need, with rotation on (disks spin
    /// under frictional torques unless the scene says otherwise) and no energy
    /// tracking.
    pub fn required_by(scene: &Scene) -> Physics {
        let m = &scene.material;
        Physics {
            friction: m.ks > 0.0 && (m.friction > 0.0 || m.wall_friction > 0.0),
            rotation: true,
            viscous_damping: scene.damping.viscous_normal > 0.0
                || scene.damping.normal_ratio > 0.0
                || scene.damping.shear_ratio > 0.0,
            rolling: m.rolling.is_some(),
            track_energy: false,
        }
    }
}

impl Scene {
    /// A scene of disks at `positions` with `radii` and every other parameter at its
    /// default.
    pub fn new(positions: Vec<[f64; 2]>, radii: Vec<f64>) -> Self {
        Scene {
            positions,
            radii,
            ..Scene::default()
        }
    }

    /// The physics in force: the declared one, or the derived one.
    pub fn physics(&self) -> Physics {
        self.physics.unwrap_or_else(|| Physics::required_by(self))
    }

    /// The skin in force, m.
    pub fn skin(&self) -> f64 {
        self.neighbor.skin.unwrap_or_else(|| {
            if self.radii.is_empty() {
                0.0
            } else {
                0.1 * 2.0 * self.radii.iter().sum::<f64>() / self.radii.len() as f64
            }
        })
    }
}
