//! The biaxial experiment as a state machine, one DEM step per call of
//! [`Biaxial::advance`]: radius expansion, cycling to equilibrium, isotropic
//! consolidation by servo, the test friction and re-equilibration (the reference
//! state), then shearing at constant platen speed with servo-held lateral walls.

use crate::control::{WallServo, wall_stress};
use crate::rng::Rng;
use crate::scene::{Material, Neighbor, Physics, Scene, TimeStep, Wall};
use crate::sim::PackingSummary;
use crate::{Contact, SimState, Simulation, WallState};

use super::ProtocolError;
use super::config::{BiaxialConfig, DampingFrame, MAX_ROWS};
use super::specimen::{self, Placement};

/// Wall indices of the specimen box (the order of [`Wall::rectangle`]).
pub const BOTTOM: usize = 0;
/// Top platen.
pub const TOP: usize = 1;
/// Left lateral wall.
pub const LEFT: usize = 2;
/// Right lateral wall.
pub const RIGHT: usize = 3;

/// Where the experiment is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// Radius expansion in stages (random specimens).
    Expand,
    /// Cycling at the generation friction until equilibrium.
    Settle,
    /// Isotropic consolidation: all four walls servo-held at the confining stress.
    Consolidate,
    /// Test friction set; re-equilibration under the same servos.
    Equilibrate,
    /// Platens at constant speed, lateral walls servo-held.
    Shear,
    /// Final axial strain reached.
    Done,
}

impl Phase {
    /// The integer code stored in files (0 to 5 in the order above).
    pub fn code(self) -> i64 {
        self as i64
    }

    /// The phase of a code.
    pub fn from_code(code: i64) -> Option<Phase> {
        [
            Phase::Expand,
            Phase::Settle,
            Phase::Consolidate,
            Phase::Equilibrate,
            Phase::Shear,
            Phase::Done,
        ]
        .get(usize::try_from(code).ok()?)
        .copied()
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Expand => "expand",
            Phase::Settle => "settle",
            Phase::Consolidate => "consolidate",
            Phase::Equilibrate => "equilibrate",
            Phase::Shear => "shear",
            Phase::Done => "done",
        }
    }
}

/// The reference (consolidated, test-friction, equilibrated) state's geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Specimen height H0 (platen distance), m.
    pub height: f64,
    /// Specimen width W0 (lateral wall distance), m.
    pub width: f64,
    /// Step at which it was reached.
    pub step: u64,
    /// Time at which it was reached, s.
    pub time: f64,
}

/// Declares the time-series row once: the struct of named values [`RowValues`], the
/// column names [`COLUMNS`] and the stored row [`Row`] all come from this list, so a
/// value cannot land in another column's place.
macro_rules! time_series {
    ($($(#[doc = $doc:expr])* $name:ident,)*) => {
        /// One time-series row by name (see [`COLUMNS`] for units and conventions).
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct RowValues {
            $($(#[doc = $doc])* pub $name: f64,)*
        }

        /// Names of the time-series columns, in [`Row`] order: the fields of
        /// [`RowValues`]. Stresses are compression positive, Pa; strains compression
        /// positive, relative to the reference state (NaN before it); the interior
        /// stress is the Love–Weber stress of the particles inside the specimen less
        /// the interior margin at each side ([`BiaxialConfig::interior_margins`]);
        /// `q_interior` is the interior deviator of SPEC's quasi-static check, from
        /// full-width and full-height slices ([`Biaxial::interior_deviator`]);
        /// `coordination` counts every contact (walls once), `mechanical_coordination`
        /// leaves rattlers out ([`PackingSummary`]); overlaps are over the pair's mean
        /// diameter; `porosity` is `1 - sum(pi r^2) / (W H)`.
        pub const COLUMNS: [&str; [$(stringify!($name)),*].len()] = [$(stringify!($name)),*];

        /// One time-series row as stored, in [`COLUMNS`] order.
        pub type Row = [f64; COLUMNS.len()];

        impl RowValues {
            /// The row as stored, in [`COLUMNS`] order.
            pub fn to_row(self) -> Row {
                [$(self.$name),*]
            }
        }
    };
}

time_series! {
    /// Steps taken.
    step,
    /// Simulated time, s.
    time,
    /// [`Phase::code`] of the phase.
    phase,
    /// Time step, s.
    dt,
    /// Distance between the lateral walls, m.
    width,
    /// Distance between the platens, m.
    height,
    /// Axial strain, compression positive.
    axial_strain,
    /// Lateral strain, compression positive.
    lateral_strain,
    /// Volumetric strain `1 - W H / (W0 H0)`, compression positive.
    volumetric_strain,
    /// Wall stresses, Pa, compression positive: bottom, top, left, right.
    stress_bottom,
    /// See `stress_bottom`.
    stress_top,
    /// See `stress_bottom`.
    stress_left,
    /// See `stress_bottom`.
    stress_right,
    /// Mean of the platens' stresses, Pa.
    sigma_axial,
    /// Mean of the lateral walls' stresses, Pa.
    sigma_lateral,
    /// Deviator `sigma_axial - sigma_lateral`, Pa.
    q,
    /// Mean stress `(sigma_axial + sigma_lateral) / 2`, Pa.
    p,
    /// Interior Love–Weber stress, Pa, compression positive ([`Biaxial::interior_stress`]).
    interior_xx,
    /// See `interior_xx`.
    interior_yy,
    /// See `interior_xx`.
    interior_xy,
    /// See `interior_xx`.
    interior_yx,
    /// Contacts per particle, walls once.
    coordination,
    /// Mean unbalanced force over mean contact force.
    unbalanced_ratio,
    /// Kinetic energy, J.
    kinetic_energy,
    /// Fraction of contacts at the Coulomb limit.
    sliding_fraction,
    /// Inertial number of the shearing (NaN in other phases).
    inertial_number,
    /// Interior deviator from full-width and full-height slices, Pa.
    q_interior,
    /// Contacts per particle without rattlers.
    mechanical_coordination,
    /// Mean overlap over the pair's mean diameter.
    overlap_mean,
    /// Largest overlap over the pair's mean diameter.
    overlap_max,
    /// Porosity `1 - sum(pi r^2) / (W H)`.
    porosity,
}

/// What a step did besides stepping.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Progress {
    /// The phase changed at this step.
    pub phase_changed: bool,
    /// A snapshot is due now, at this axial strain (the index into
    /// `output.snapshot_strains`).
    pub snapshot: Option<usize>,
    /// The experiment is complete.
    pub done: bool,
    /// The shearing crossed a multiple of `output.strain_interval` at this step: a
    /// time-series row is due.
    pub strain_row: bool,
}

/// A snapshot: particles by id, walls and every contact.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Step.
    pub step: u64,
    /// Time, s.
    pub time: f64,
    /// Phase.
    pub phase: Phase,
    /// Axial strain (NaN before the reference state).
    pub axial_strain: f64,
    /// Centres, m.
    pub positions: Vec<[f64; 2]>,
    /// Half-step velocities, m/s.
    pub velocities: Vec<[f64; 2]>,
    /// Half-step spins, rad/s.
    pub spins: Vec<f64>,
    /// Rotation angles, rad.
    pub angles: Vec<f64>,
    /// Radii, m.
    pub radii: Vec<f64>,
    /// Walls.
    pub walls: Vec<WallState>,
    /// Wall stresses (bottom, top, left, right), compression positive, Pa.
    pub wall_stress: [f64; 4],
    /// Every touching contact.
    pub contacts: Vec<Contact>,
}

/// Everything a resumed experiment needs besides its configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ProtocolState {
    /// The simulation.
    pub sim: SimState,
    /// Phase.
    pub phase: Phase,
    /// Steps taken in the current phase (or expansion stage).
    pub phase_steps: u64,
    /// Expansion stages completed.
    pub stage: u32,
    /// Radius multiplier of each expansion stage.
    pub stage_factor: f64,
    /// The reference state, once reached.
    pub reference: Option<Reference>,
    /// Index of the next snapshot strain.
    pub next_snapshot: usize,
    /// State of the experiment's random generator after placement.
    pub rng: [u64; 4],
    /// Integral terms of the four wall servos (bottom, top, left, right), m/s.
    pub servo_integral: [f64; 4],
    /// Multiples of `output.strain_interval` the shearing has recorded rows at.
    pub strain_rows: u64,
}

/// Largest displacement in a check interval, as a fraction of the mean radius, of
/// a packing at rest [choice]: 1e-3, so a cycling packing whose disks still creep
/// (at 1e-2 to 1e-1 m/s in the paper's specimen) is not taken for one at rest.
const REST_FRACTION: f64 = 1e-3;

/// Largest loop gain of a servo against its wall's viscous force (see
/// `Biaxial::viscous_servo_gain`) [choice]: half of the value at which it overshoots.
const VISCOUS_SERVO_GAIN_LIMIT: f64 = 0.5;

/// A running biaxial experiment.
#[derive(Debug)]
pub struct Biaxial {
    cfg: BiaxialConfig,
    sim: Simulation,
    phase: Phase,
    phase_steps: u64,
    stage: u32,
    stage_factor: f64,
    reference: Option<Reference>,
    next_snapshot: usize,
    rng: Rng,
    servo: WallServo,
    servo_integral: [f64; 4],
    strain_rows: u64,
}

impl Biaxial {
    /// Validates the configuration, places the specimen and builds the simulation.
    pub fn new(cfg: BiaxialConfig) -> Result<Self, ProtocolError> {
        cfg.validate()?;
        let mut rng = Rng::new(cfg.seed);
        let placed = specimen::place(&cfg.specimen, &mut rng)?;
        Self::build(cfg, placed, rng)
    }

    /// The experiment on the caller's packing: `cfg` and `placed` as
    /// [`super::take_given`] made them (kind `given`), settled in its box, then
    /// consolidated and sheared as any specimen.
    pub fn with_packing(cfg: BiaxialConfig, placed: Placement) -> Result<Self, ProtocolError> {
        cfg.validate()?;
        if cfg.specimen.kind != super::SpecimenKind::Given {
            return Err(ProtocolError::InvalidParameter {
                field: "specimen.kind",
                value: format!("{:?}", cfg.specimen.kind).to_lowercase(),
                reason: "a packing from the caller is a `given` specimen (see take_given)",
            });
        }
        let rng = Rng::new(cfg.seed);
        Self::build(cfg, placed, rng)
    }

    fn build(cfg: BiaxialConfig, placed: Placement, rng: Rng) -> Result<Self, ProtocolError> {
        let s = &cfg.specimen;
        let m = &cfg.material;
        let (sol, dmp) = (&m.solid, &m.damping);
        let mean_r = cfg.mean_radius();
        let friction_physics =
            sol.ks > 0.0 && (s.friction > 0.0 || sol.friction > 0.0 || sol.wall_friction > 0.0);
        let scene = Scene {
            positions: placed.positions,
            radii: placed.radii,
            // Generation and consolidation run at the specimen's friction; the
            // test's is set when the shearing's equilibration starts.
            material: Material {
                friction: s.friction,
                ..*sol
            },
            damping: *dmp,
            time_step: TimeStep::Auto {
                factor: m.time_step_factor,
                reference_pressure: Some(cfg.test.confining_stress),
            },
            walls: Wall::rectangle(0.0, 0.0, s.width, s.height).to_vec(),
            physics: Some(Physics {
                friction: friction_physics,
                rotation: true,
                viscous_damping: dmp.viscous_normal > 0.0
                    || cfg.test.shear_viscous_damping > 0.0
                    || dmp.normal_ratio > 0.0
                    || dmp.shear_ratio > 0.0,
                rolling: sol.rolling.is_some(),
                track_energy: false,
            }),
            neighbor: Neighbor {
                // 0.1 of the final mean diameter (the engine's default rule, applied
                // to the radii after expansion).
                skin: Some(0.2 * mean_r),
                ..Neighbor::default()
            },
            seed: cfg.seed,
            ..Scene::default()
        };
        let sim = Simulation::new(scene)?;
        let (phase, stage_factor) = match s.kind {
            super::SpecimenKind::Random => (
                Phase::Expand,
                placed.expansion.powf(1.0 / s.expansion_stages as f64),
            ),
            super::SpecimenKind::Hexagonal | super::SpecimenKind::Given => (Phase::Settle, 1.0),
        };
        let servo = WallServo {
            alpha: cfg.test.servo_alpha,
            max_speed: cfg.consolidation_servo_cap(),
            integral_steps: cfg.test.servo_integral_steps,
        };
        Ok(Biaxial {
            cfg,
            sim,
            phase,
            phase_steps: 0,
            stage: 0,
            stage_factor,
            reference: None,
            next_snapshot: 0,
            rng,
            servo,
            servo_integral: [0.0; 4],
            strain_rows: 0,
        })
    }

    /// Continues an experiment from a state taken with [`Biaxial::state`].
    pub fn resume(cfg: BiaxialConfig, state: ProtocolState) -> Result<Self, ProtocolError> {
        cfg.validate()?;
        let bad = |field: &'static str, value: String, reason: &'static str| {
            Err(ProtocolError::InvalidParameter {
                field,
                value,
                reason,
            })
        };
        // A restored protocol state is checked against its scene as a scene is: a
        // crafted counter would otherwise keep a run in a phase it can never leave.
        let phase_budget = match state.phase {
            Phase::Shear | Phase::Done => cfg.test.max_shear_steps,
            Phase::Expand => cfg.specimen.stage_steps.max(1),
            _ => cfg.test.max_phase_steps,
        };
        if state.phase_steps > phase_budget {
            return bad(
                "checkpoint.phase_steps",
                state.phase_steps.to_string(),
                "more steps in the phase than its budget allows",
            );
        }
        if state.stage > cfg.specimen.expansion_stages {
            return bad(
                "checkpoint.stage",
                state.stage.to_string(),
                "beyond specimen.expansion_stages",
            );
        }
        if state.next_snapshot > cfg.output.snapshot_strains.len() {
            return bad(
                "checkpoint.next_snapshot",
                state.next_snapshot.to_string(),
                "beyond output.snapshot_strains",
            );
        }
        let finite_integral = state.servo_integral.iter().all(|v| v.is_finite());
        if !(state.stage_factor.is_finite() && state.stage_factor > 0.0 && finite_integral) {
            return bad(
                "checkpoint.stage_factor",
                format!("{} / {:?}", state.stage_factor, state.servo_integral),
                "the expansion factor and servo integrals must be finite (the factor > 0)",
            );
        }
        if let Some(r) = state.reference
            && !(r.height.is_finite() && r.height > 0.0 && r.width.is_finite() && r.width > 0.0)
        {
            return bad(
                "checkpoint.reference",
                format!("{} x {}", r.width, r.height),
                "the reference size must be finite and positive",
            );
        }
        let sim = Simulation::from_state(state.sim)?;
        if sim.walls().len() != 4 {
            return Err(ProtocolError::InvalidParameter {
                field: "checkpoint.walls",
                value: sim.walls().len().to_string(),
                reason: "a biaxial specimen has four walls",
            });
        }
        let servo = WallServo {
            alpha: cfg.test.servo_alpha,
            max_speed: cfg.consolidation_servo_cap(),
            integral_steps: cfg.test.servo_integral_steps,
        };
        Ok(Biaxial {
            cfg,
            sim,
            phase: state.phase,
            phase_steps: state.phase_steps,
            stage: state.stage,
            stage_factor: state.stage_factor,
            reference: state.reference,
            next_snapshot: state.next_snapshot,
            rng: Rng::from_state(state.rng),
            servo,
            servo_integral: state.servo_integral,
            strain_rows: state.strain_rows,
        })
    }

    /// The full state, for a checkpoint.
    pub fn state(&self) -> ProtocolState {
        ProtocolState {
            sim: self.sim.state(),
            phase: self.phase,
            phase_steps: self.phase_steps,
            stage: self.stage,
            stage_factor: self.stage_factor,
            reference: self.reference,
            next_snapshot: self.next_snapshot,
            rng: self.rng.state(),
            servo_integral: self.servo_integral,
            strain_rows: self.strain_rows,
        }
    }

    /// The configuration.
    pub fn config(&self) -> &BiaxialConfig {
        &self.cfg
    }

    /// The simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    /// The reference state, once reached.
    pub fn reference(&self) -> Option<Reference> {
        self.reference
    }

    /// Whether the experiment is complete.
    pub fn is_done(&self) -> bool {
        self.phase == Phase::Done
    }

    /// The axial strain rate of the shearing, 1/s.
    pub fn strain_rate(&self) -> f64 {
        self.cfg.strain_rate()
    }

    /// Current specimen width (lateral wall distance) and height (platen distance), m.
    pub fn size(&self) -> (f64, f64) {
        let w = self.sim.walls();
        (
            w[RIGHT].point[0] - w[LEFT].point[0],
            w[TOP].point[1] - w[BOTTOM].point[1],
        )
    }

    /// Wall stresses (bottom, top, left, right), compression positive, Pa.
    pub fn wall_stresses(&self) -> [f64; 4] {
        let (wd, ht) = self.size();
        let t = self.cfg.material.solid.thickness;
        let w = self.sim.walls();
        [
            wall_stress(&w[BOTTOM], wd * t),
            wall_stress(&w[TOP], wd * t),
            wall_stress(&w[LEFT], ht * t),
            wall_stress(&w[RIGHT], ht * t),
        ]
    }

    /// Axial strain `(H0 - H) / H0`, compression positive (NaN before the reference).
    pub fn axial_strain(&self) -> f64 {
        self.reference
            .map_or(f64::NAN, |r| (r.height - self.size().1) / r.height)
    }

    /// Deviator `q = sigma_axial - sigma_lateral`, Pa.
    pub fn deviator(&self) -> f64 {
        let s = self.wall_stresses();
        0.5 * (s[0] + s[1]) - 0.5 * (s[2] + s[3])
    }

    /// The interior region `[x0, y0, x1, y1]` of the Love–Weber stress.
    pub fn interior(&self) -> [f64; 4] {
        let w = self.sim.walls();
        let (x0, x1) = (w[LEFT].point[0], w[RIGHT].point[0]);
        let (y0, y1) = (w[BOTTOM].point[1], w[TOP].point[1]);
        let [mx, my] = self.cfg.interior_margins(x1 - x0, y1 - y0);
        [x0 + mx, y0 + my, x1 - mx, y1 - my]
    }

    /// Interior Love–Weber stress, compression positive, Pa (`-sigma` of
    /// [`Simulation::love_weber_stress`]).
    pub fn interior_stress(&self) -> Result<[[f64; 2]; 2], ProtocolError> {
        self.interior_stress_of(&self.sim.contacts())
    }

    fn interior_stress_of(&self, contacts: &[Contact]) -> Result<[[f64; 2]; 2], ProtocolError> {
        let s = self.sim.love_weber_stress_of(self.interior(), contacts)?;
        Ok([[-s[0][0], -s[0][1]], [-s[1][0], -s[1][1]]])
    }

    /// The interior deviator (compression positive, Pa) that SPEC section 2, item 3
    /// (a) sets against the platens': `sigma_yy` of the full-width slice between the
    /// platens less the margin at each, minus `sigma_xx` of the full-height slice
    /// between the lateral walls less the margin at each (Love–Weber, by disk area).
    /// In equilibrium every full-width cross-section carries the platen force, so the
    /// axial slice's `sigma_yy` is the platen stress exactly whatever the stress
    /// heterogeneity inside (a shear band, the softer layers along the lateral
    /// walls), and likewise `sigma_xx` the lateral walls' stress: what separates
    /// them is body force (damping, inertia) only. The central region of
    /// [`Biaxial::interior`] cuts the band's ends and the wall layers, and differs
    /// from the walls by their heterogeneity as well (measured on the paper's
    /// specimen at 15 % strain: 6-10 % at every rate).
    pub fn interior_deviator(&self) -> Result<f64, ProtocolError> {
        self.interior_deviator_of(&self.sim.contacts())
    }

    fn interior_deviator_of(&self, contacts: &[Contact]) -> Result<f64, ProtocolError> {
        let w = self.sim.walls();
        let (x0, x1) = (w[LEFT].point[0], w[RIGHT].point[0]);
        let (y0, y1) = (w[BOTTOM].point[1], w[TOP].point[1]);
        let [mx, my] = self.cfg.interior_margins(x1 - x0, y1 - y0);
        let axial = self
            .sim
            .love_weber_stress_of([x0, y0 + my, x1, y1 - my], contacts)?;
        let lateral = self
            .sim
            .love_weber_stress_of([x0 + mx, y0, x1 - mx, y1], contacts)?;
        // Tension positive in the engine: compression-positive yy - xx.
        Ok(lateral[0][0] - axial[1][1])
    }

    /// The loop gain of a servo against the viscous part of its wall's force: the
    /// servo moves the wall at `alpha A / (k dt)` per pascal of error, and the wall's
    /// viscous contacts answer with `sum c / A` pascals per m/s, so one step feeds
    /// back `alpha (c / k) / dt` of the error, where for Eq. 2's damping against a
    /// wall `c / k = m gamma_n / (1.5 kn)` (the same for every overlap), and for the
    /// linear model's `c / k = 2 beta_n sqrt(m / kn)`. Above 1 each step overshoots,
    /// above 2 the oscillation grows (measured: a gain of 5.3, the paper's specimen
    /// at gamma_n 5e6, left the lateral stress 365 % off and q negative, with every
    /// force finite). `damping` is gamma_n for Hertz, beta_n for the linear model.
    fn viscous_servo_gain(&self, damping: f64) -> f64 {
        let mat = &self.cfg.material.solid;
        let m = mat.density
            * std::f64::consts::PI
            * self.cfg.specimen.radius_max.powi(2)
            * mat.thickness;
        let c_over_k = match mat.model {
            crate::scene::ContactModel::Hertz => m * damping / (1.5 * mat.kn),
            crate::scene::ContactModel::Linear => 2.0 * damping * (m / mat.kn).sqrt(),
        };
        self.cfg.test.servo_alpha * c_over_k / self.sim.dt()
    }

    fn check_viscous_servo(&self, field: &'static str, damping: f64) -> Result<(), ProtocolError> {
        let g = self.viscous_servo_gain(damping);
        if g >= VISCOUS_SERVO_GAIN_LIMIT {
            return Err(ProtocolError::InvalidParameter {
                field,
                value: format!(
                    "{damping} (servo loop gain {g:.2} at dt {:.3e} s)",
                    self.sim.dt()
                ),
                reason: "too large for the servo-controlled walls: the loop gain \
                         servo_alpha (c / k) / dt of the wall contacts' dashpots must be \
                         below 0.5 (c / k = m gamma_n / (1.5 kn) for Hertz, \
                         2 beta_n sqrt(m / kn) for the linear model)",
            });
        }
        Ok(())
    }

    /// Speed factor of the smooth start at `t` seconds into the shearing: `(1 -
    /// cos(pi t / T)) / 2` for `t < T = 2 test.ramp_strain / rate`, then 1 (and 1
    /// without a ramp), so the platens reach the full rate at axial strain
    /// `test.ramp_strain` with no jump in speed or acceleration.
    pub fn ramp_factor(&self, t: f64) -> f64 {
        let e = self.cfg.test.ramp_strain;
        if e <= 0.0 {
            return 1.0;
        }
        let period = 2.0 * e / self.cfg.strain_rate();
        if t >= period {
            1.0
        } else {
            0.5 * (1.0 - (std::f64::consts::PI * t.max(0.0) / period).cos())
        }
    }

    /// The affine velocity field `[b_x, b_y, L_xx, L_xy, L_yx, L_yy]` the four walls
    /// impose: along x linear between the lateral walls' speeds, along y between the
    /// platens'.
    pub fn mean_flow(&self) -> [f64; 6] {
        let w = self.sim.walls();
        let (xl, xr) = (w[LEFT].point[0], w[RIGHT].point[0]);
        let (yb, yt) = (w[BOTTOM].point[1], w[TOP].point[1]);
        let lxx = (w[RIGHT].velocity[0] - w[LEFT].velocity[0]) / (xr - xl);
        let lyy = (w[TOP].velocity[1] - w[BOTTOM].velocity[1]) / (yt - yb);
        [
            w[LEFT].velocity[0] - lxx * xl,
            w[BOTTOM].velocity[1] - lyy * yb,
            lxx,
            0.0,
            0.0,
            lyy,
        ]
    }

    /// Sets the servo velocity of the walls `which`; `integral` adds each wall's
    /// integral term (the lateral walls while shearing).
    fn servo_walls(
        &mut self,
        which: &[usize],
        integral: bool,
        cap_factor: f64,
    ) -> Result<(), ProtocolError> {
        let target = self.cfg.test.confining_stress;
        let servo = if cap_factor == 1.0 {
            self.servo
        } else {
            WallServo {
                max_speed: self.servo.max_speed * cap_factor,
                ..self.servo
            }
        };
        let (wd, ht) = self.size();
        let t = self.cfg.material.solid.thickness;
        let dt = self.sim.dt();
        for &k in which {
            let area = if k == BOTTOM || k == TOP { wd } else { ht } * t;
            let wall = self.sim.walls()[k];
            let measured = wall_stress(&wall, area);
            let s = if integral {
                servo.outward_speed_pi(
                    measured,
                    target,
                    area,
                    wall.stiffness,
                    dt,
                    &mut self.servo_integral[k],
                )
            } else {
                servo.outward_speed(measured, target, area, wall.stiffness, dt)
            };
            self.sim
                .set_wall_velocity(k, [-s * wall.normal[0], -s * wall.normal[1]])?;
        }
        Ok(())
    }

    fn consolidated(&self) -> bool {
        let target = self.cfg.test.confining_stress;
        let tol = self.cfg.test.stress_tolerance;
        self.wall_stresses()
            .iter()
            .all(|s| (s - target).abs() <= tol * target)
            && self.equilibrium(self.cfg.test.equilibrium_ratio)
    }

    /// Unbalanced-force ratio below `tolerance` (and some contact to measure it by).
    fn equilibrium(&self, tolerance: f64) -> bool {
        let st = self.sim.stats();
        st.contacts > 0 && st.unbalanced_force_ratio(self.sim.len()) < tolerance
    }

    /// No disk moves more than [`REST_FRACTION`] of the mean radius in a check
    /// interval: an equilibrium the contact-force ratio cannot measure. A lattice
    /// placed with gaps between its sites has no contacts at all; a monodisperse
    /// random packing at the target porosity can order locally and unjam while it
    /// cycles, keeping a handful of contacts whose ratio of unbalanced to contact
    /// force stays near 0.1 however still the disks are (the paper's specimen D did,
    /// and cycled without end). Consolidation then compacts either under the servos.
    /// Spins are left out: a disk that touches nothing keeps its spin undamped.
    fn at_rest(&self) -> bool {
        let dt = self.sim.dt();
        let reach = REST_FRACTION * self.cfg.mean_radius();
        let per_check = dt * self.cfg.test.check_interval as f64;
        self.sim
            .velocities()
            .iter()
            .all(|v| (v[0] * v[0] + v[1] * v[1]).sqrt() * per_check < reach)
    }

    fn check_due(&self) -> bool {
        self.phase_steps
            .is_multiple_of(self.cfg.test.check_interval)
    }

    fn give_up(&self) -> Result<(), ProtocolError> {
        if self.phase_steps >= self.cfg.test.max_phase_steps {
            return Err(ProtocolError::NotInEquilibrium {
                phase: self.phase.name(),
                steps: self.phase_steps,
                ratio: self.sim.stats().unbalanced_force_ratio(self.sim.len()),
                stresses: self.wall_stresses(),
            });
        }
        Ok(())
    }

    /// One DEM step and whatever phase change it completes.
    pub fn advance(&mut self) -> Result<Progress, ProtocolError> {
        let mut p = Progress::default();
        match self.phase {
            Phase::Done => {
                p.done = true;
                return Ok(p);
            }
            Phase::Expand => {
                if self.phase_steps == 0 {
                    self.sim.scale_radii(self.stage_factor)?;
                }
                self.sim.step()?;
                self.phase_steps += 1;
                if self.phase_steps >= self.cfg.specimen.stage_steps.max(1) {
                    self.stage += 1;
                    self.phase_steps = 0;
                    if self.stage == self.cfg.specimen.expansion_stages {
                        self.phase = Phase::Settle;
                        p.phase_changed = true;
                    }
                }
            }
            Phase::Settle => {
                self.sim.step()?;
                self.phase_steps += 1;
                if self.check_due()
                    && (self.equilibrium(self.cfg.specimen.equilibrium_ratio) || self.at_rest())
                {
                    self.phase = Phase::Consolidate;
                    self.phase_steps = 0;
                    p.phase_changed = true;
                } else {
                    self.give_up()?;
                }
            }
            Phase::Consolidate | Phase::Equilibrate => {
                if self.phase_steps == 0 && self.phase == Phase::Consolidate {
                    let (model, d) = (self.cfg.material.solid.model, self.cfg.material.damping);
                    let keys = crate::scene::DampingKeys::CONFIG;
                    match model {
                        crate::scene::ContactModel::Hertz => {
                            self.check_viscous_servo(keys.viscous_normal, d.viscous_normal)?
                        }
                        crate::scene::ContactModel::Linear => {
                            self.check_viscous_servo(keys.normal_ratio, d.normal_ratio)?
                        }
                    }
                    // The specimen has its radii and contacts, so its time step is
                    // near the shearing's: a rate that cannot end (whose servo cap,
                    // derived from it, could not even consolidate) fails here.
                    self.check_shear_budget()?;
                }
                self.servo_walls(&[BOTTOM, TOP, LEFT, RIGHT], false, 1.0)?;
                self.sim.step()?;
                self.phase_steps += 1;
                if self.check_due() && self.consolidated() {
                    p.phase_changed = true;
                    self.phase_steps = 0;
                    if self.phase == Phase::Consolidate {
                        self.sim.set_friction(self.cfg.material.solid.friction)?;
                        self.phase = Phase::Equilibrate;
                    } else {
                        self.start_shear()?;
                        if self.snapshot_due() {
                            p.snapshot = Some(self.next_snapshot);
                            self.next_snapshot += 1;
                        }
                    }
                } else {
                    self.give_up()?;
                }
            }
            Phase::Shear => {
                let t = self.reference.map_or(0.0, |r| self.sim.time() - r.time);
                let ramp = self.ramp_factor(t);
                self.servo_walls(&[LEFT, RIGHT], true, ramp * self.cfg.test.shear_servo_cap)?;
                self.set_platen_speed(ramp)?;
                if self.cfg.test.shear_damping_frame == DampingFrame::MeanFlow {
                    self.sim.set_damping_flow(Some(self.mean_flow()))?;
                }
                if self.phase_steps >= self.cfg.test.max_shear_steps {
                    return Err(ProtocolError::Limit {
                        field: "test.max_shear_steps",
                        message: format!(
                            "the shearing reached {} steps at axial strain {:.4e}, short of test.final_strain {}",
                            self.phase_steps,
                            self.axial_strain(),
                            self.cfg.test.final_strain
                        ),
                    });
                }
                self.sim.step()?;
                self.phase_steps += 1;
                let every = self.cfg.output.strain_interval;
                if every > 0.0 {
                    let k = (self.axial_strain() / every).floor();
                    if k >= 1.0 && k as u64 > self.strain_rows {
                        self.strain_rows = k as u64;
                        p.strain_row = true;
                    }
                }
                if self.snapshot_due() {
                    p.snapshot = Some(self.next_snapshot);
                    self.next_snapshot += 1;
                }
                if self.axial_strain() >= self.cfg.test.final_strain {
                    for k in 0..4 {
                        self.sim.set_wall_velocity(k, [0.0, 0.0])?;
                    }
                    self.phase = Phase::Done;
                    p.phase_changed = true;
                    p.done = true;
                }
            }
        }
        Ok(p)
    }

    fn snapshot_due(&self) -> bool {
        self.cfg
            .output
            .snapshot_strains
            .get(self.next_snapshot)
            .is_some_and(|&e| self.axial_strain() >= e)
    }

    fn start_shear(&mut self) -> Result<(), ProtocolError> {
        let (w, h) = self.size();
        self.reference = Some(Reference {
            height: h,
            width: w,
            step: self.sim.step_count(),
            time: self.sim.time(),
        });
        self.check_viscous_servo(
            "test.shear_viscous_damping",
            self.cfg.test.shear_viscous_damping,
        )?;
        self.check_shear_budget()?;
        let t = &self.cfg.test;
        if t.replicate > 0 {
            // A generator of its own, so the experiment's stream is untouched.
            let mut rng = Rng::new(self.cfg.seed ^ t.replicate.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let eps = 1e-12 * 2.0 * self.cfg.mean_radius();
            let d: Vec<[f64; 2]> = (0..self.sim.len())
                .map(|_| [rng.range(-eps, eps), rng.range(-eps, eps)])
                .collect();
            self.sim.displace(&d)?;
        }
        let t = &self.cfg.test;
        self.sim.set_local_damping(t.shear_damping)?;
        self.sim.set_viscous_damping(t.shear_viscous_damping)?;
        self.sim.set_damping_flow(None)?;
        self.set_platen_speed(self.ramp_factor(0.0))?;
        self.phase = Phase::Shear;
        Ok(())
    }

    /// Refuses, when the consolidation and again when the shearing starts (with the
    /// time step then), a rate that needs more than
    /// `test.max_shear_steps` steps, or more rows than [`MAX_ROWS`]: a run that would
    /// not end in a lifetime, or not fit in memory, fails now with the numbers.
    fn check_shear_budget(&self) -> Result<(), ProtocolError> {
        let (t, o) = (&self.cfg.test, &self.cfg.output);
        let rate = self.cfg.strain_rate();
        let dt = self.sim.dt();
        let need = (t.final_strain + t.ramp_strain) / (rate * dt);
        // NaN (a zero rate or step) counts as too many.
        if need.is_nan() || need > t.max_shear_steps as f64 {
            return Err(ProtocolError::Limit {
                field: "test.max_shear_steps",
                message: format!(
                    "the shearing to test.final_strain {} at {rate:.3e} 1/s with a time step of {dt:.3e} s needs about {need:.3e} steps, above the limit of {}: raise the rate (test.inertial_number or test.strain_rate) or the limit",
                    t.final_strain, t.max_shear_steps
                ),
            });
        }
        let by_strain = if o.strain_interval > 0.0 {
            t.final_strain / o.strain_interval
        } else {
            0.0
        };
        let rows = need / o.record_interval as f64 + by_strain;
        if rows > MAX_ROWS {
            return Err(ProtocolError::Limit {
                field: "output.record_interval",
                message: format!(
                    "the shearing would record about {rows:.3e} time-series rows (every {} steps of {need:.3e}, and every {} of axial strain), above {MAX_ROWS:e} (2.5 GB held in memory): raise output.record_interval or output.strain_interval",
                    o.record_interval, o.strain_interval
                ),
            });
        }
        Ok(())
    }

    /// Platens at `factor` of the full speed: the axial strain rate is `2 v / H0`, so
    /// each platen moves at `v = rate H0 / 2`.
    fn set_platen_speed(&mut self, factor: f64) -> Result<(), ProtocolError> {
        let h = self.reference.map_or(self.size().1, |r| r.height);
        let v = 0.5 * self.cfg.strain_rate() * h * factor;
        self.sim.set_wall_velocity(BOTTOM, [0.0, v])?;
        self.sim.set_wall_velocity(TOP, [0.0, -v])?;
        Ok(())
    }

    /// The time-series row of the current state, in [`COLUMNS`] order.
    pub fn row(&self) -> Result<Row, ProtocolError> {
        let sim = &self.sim;
        let st = sim.stats();
        let n = sim.len();
        let (w, h) = self.size();
        let s = self.wall_stresses();
        let (sa, sl) = (0.5 * (s[0] + s[1]), 0.5 * (s[2] + s[3]));
        let p_mean = 0.5 * (sa + sl);
        let (ea, el, ev) = match self.reference {
            Some(r) => (
                (r.height - h) / r.height,
                (r.width - w) / r.width,
                1.0 - (w * h) / (r.width * r.height),
            ),
            None => (f64::NAN, f64::NAN, f64::NAN),
        };
        let contacts = sim.contacts();
        let li = self.interior_stress_of(&contacts)?;
        let qi = self.interior_deviator_of(&contacts)?;
        let radii = sim.radii();
        let pack = PackingSummary::of(&contacts, &radii);
        let solid: f64 = radii.iter().map(|r| std::f64::consts::PI * r * r).sum();
        let nc = st.contacts + st.wall_contacts;
        let inertial = if self.phase == Phase::Shear && p_mean > 0.0 {
            self.cfg.strain_rate()
                * 2.0
                * self.cfg.mean_radius()
                * (self.cfg.material.solid.density / p_mean).sqrt()
        } else {
            f64::NAN
        };
        Ok(RowValues {
            step: sim.step_count() as f64,
            time: sim.time(),
            phase: self.phase.code() as f64,
            dt: sim.dt(),
            width: w,
            height: h,
            axial_strain: ea,
            lateral_strain: el,
            volumetric_strain: ev,
            stress_bottom: s[0],
            stress_top: s[1],
            stress_left: s[2],
            stress_right: s[3],
            sigma_axial: sa,
            sigma_lateral: sl,
            q: sa - sl,
            p: p_mean,
            interior_xx: li[0][0],
            interior_yy: li[1][1],
            interior_xy: li[0][1],
            interior_yx: li[1][0],
            coordination: if n == 0 {
                0.0
            } else {
                (2 * st.contacts + st.wall_contacts) as f64 / n as f64
            },
            unbalanced_ratio: st.unbalanced_force_ratio(n),
            kinetic_energy: st.kinetic_energy,
            sliding_fraction: if nc == 0 {
                0.0
            } else {
                st.sliding as f64 / nc as f64
            },
            inertial_number: inertial,
            q_interior: qi,
            mechanical_coordination: pack.mechanical_coordination,
            overlap_mean: pack.mean_overlap,
            overlap_max: pack.max_overlap,
            porosity: 1.0 - solid / (w * h),
        }
        .to_row())
    }

    /// A snapshot of the current state.
    pub fn snapshot(&self) -> Snapshot {
        let sim = &self.sim;
        Snapshot {
            step: sim.step_count(),
            time: sim.time(),
            phase: self.phase,
            axial_strain: self.axial_strain(),
            positions: sim.positions(),
            velocities: sim.velocities(),
            spins: sim.spins(),
            angles: sim.angles(),
            radii: sim.radii(),
            walls: sim.walls().to_vec(),
            wall_stress: self.wall_stresses(),
            contacts: sim.contacts(),
        }
    }
}
