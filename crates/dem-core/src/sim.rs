//! The public simulation object: builds the engine specialised to the scene, runs
//! steps, chooses and checks the time step, and answers questions about the state.

use crate::contact::normal::{Hertz, Linear, NormalModel};
use crate::contact::rolling::Sds;
use crate::contact::{FrictionNoSpin, FrictionSpin, Frictionless, Lammps, LawParams, Spec};
use crate::engine::{Contact, ContactEngine, Engine, ListState};
use crate::error::{DemError, Partner, Result};
use crate::scene::{
    ContactConvention, ContactModel, Limits, Neighbor, Physics, RollingResistance, Scene, TimeStep,
};
use crate::state::{Clock, Core, EnergyBalance, Particles, Settings, StepStats, WallState};

/// Time step used by an automatic scene with no particles, s (nothing depends on it).
const EMPTY_SCENE_DT: f64 = 1e-3;

/// The automatic step grows only when the estimate exceeds it by this factor
/// [choice]: a 25 % gain is worth a perturbation, a fluctuation of a few percent is not.
const DT_GROWTH: f64 = 1.25;

/// The automatic step shrinks when the estimate falls below it by this factor
/// [choice]: the effective factor then stays within 10 % of the one asked for (an
/// overlap must grow by 46 % to move `sqrt(m/k)` by 10 %), and far below the
/// stability limit `sqrt(2 m / k)`.
const DT_SLACK: f64 = 1.1;

/// A running 2D disk DEM simulation.
///
/// The integration is the central-difference (leapfrog) form of velocity Verlet used
/// by PFC: forces at step k come from positions `x_k` and velocities `v_(k-1/2)`,
/// then `v_(k+1/2) = v_(k-1/2) + a_k dt` and `x_(k+1) = x_k + v_(k+1/2) dt`.
/// The scene's velocities are those at t = 0 (the first kick is half a step);
/// [`Simulation::velocities`] are the half-step velocities `v_(k-1/2)` after k steps.
///
/// When a step's contact checks fail (overlap beyond the limit, a non-finite force;
/// see [`DemError`]) it returns before anything moves: positions and velocities are
/// those before the failing step (the failed force evaluation has updated the contact
/// histories and forces). Energy growth is measured once a step has completed, so
/// [`DemError::EnergyGrowth`] leaves the state of the step it names, the one at which
/// the growth was found; a non-finite position or velocity from the integration is
/// likewise reported after the step. Every later call returns the same error.
pub struct Simulation {
    core: Core,
    engine: Box<dyn ContactEngine>,
    failed: Option<DemError>,
    seed: u64,
    n_walls_moving_at_start: bool,
}

impl std::fmt::Debug for Simulation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulation")
            .field("particles", &self.core.n())
            .field("walls", &self.core.walls.len())
            .field("step", &self.core.clock.step)
            .field("time", &self.core.clock.time)
            .field("dt", &self.core.clock.dt)
            .field("physics", &self.core.settings.physics)
            .finish()
    }
}

/// The one place where a scene's choice of physics becomes a concrete law: the engine
/// compiled for its normal model, its friction and rotation, its rolling resistance,
/// its convention and its dashpots, so that a scene runs only the code it needs. A
/// new sub-model is one arm here. The LAMMPS convention exists for Hertz without
/// rolling (validation refuses the others), so only those engines are compiled with it.
fn engine_for(
    physics: &Physics,
    convention: ContactConvention,
    model: ContactModel,
) -> Box<dyn ContactEngine> {
    fn damped<S: Spec>(viscous: bool) -> Box<dyn ContactEngine> {
        if viscous {
            Box::new(Engine::<S, true>::new())
        } else {
            Box::new(Engine::<S, false>::new())
        }
    }
    fn with_normal<N: NormalModel>(p: &Physics) -> Box<dyn ContactEngine> {
        let v = p.viscous_damping;
        match (p.friction, p.rotation, p.rolling) {
            (false, _, _) => damped::<Frictionless<N>>(v),
            (true, false, _) => damped::<FrictionNoSpin<N>>(v),
            (true, true, false) => damped::<FrictionSpin<N>>(v),
            (true, true, true) => damped::<FrictionSpin<N, Sds>>(v),
        }
    }
    let v = physics.viscous_damping;
    match (model, convention) {
        (ContactModel::Hertz, ContactConvention::Lammps) => {
            // Frictionless contacts are the same under both conventions.
            match (physics.friction, physics.rotation) {
                (false, _) => damped::<Frictionless>(v),
                (true, false) => damped::<Lammps<FrictionNoSpin>>(v),
                (true, true) => damped::<Lammps<FrictionSpin>>(v),
            }
        }
        (ContactModel::Hertz, ContactConvention::Granhet) => with_normal::<Hertz>(physics),
        (ContactModel::Linear, _) => with_normal::<Linear>(physics),
    }
}

/// The coefficients the kernels read, from the scene's material and damping.
fn law_params(m: &crate::scene::Material, damping: &crate::scene::Damping) -> LawParams {
    let r = m.rolling.unwrap_or(RollingResistance {
        stiffness: 0.0,
        damping: 0.0,
        friction: 0.0,
    });
    LawParams {
        kn: m.kn,
        ks: m.ks,
        mu: m.friction,
        mu_wall: m.wall_friction,
        gamma_n: damping.viscous_normal,
        beta_n: damping.normal_ratio,
        beta_s: damping.shear_ratio,
        kr: r.stiffness,
        gamma_r: r.damping,
        mu_r: r.friction,
    }
}

impl Simulation {
    /// Validates the scene and prepares the first step. Initial overlaps beyond
    /// `limits.max_overlap_ratio` (coincident centres among them) are an error.
    pub fn new(mut scene: Scene) -> Result<Self> {
        scene.validate()?;
        let n = scene.positions.len();
        let physics = scene.physics();
        let m = scene.material;
        let walls = scene
            .walls
            .iter()
            .map(|w| {
                let len = w.normal[0].hypot(w.normal[1]);
                WallState {
                    point: w.point,
                    normal: [w.normal[0] / len, w.normal[1] / len],
                    velocity: w.velocity,
                    force: [0.0, 0.0],
                    contacts: 0,
                    stiffness: 0.0,
                    ref_point: w.point,
                }
            })
            .collect();
        let periodic = [scene.periodic.x, scene.periodic.y];
        let skin = if n == 0 { 1.0 } else { scene.skin() };
        // The scene's arrays move into the state instead of being copied: the first
        // list build below set the peak memory of a run while the scene's copies
        // were still held.
        let pos = std::mem::take(&mut scene.positions);
        let ref_pos = pos.clone();
        let vel = if scene.velocities.is_empty() {
            vec![[0.0; 2]; n]
        } else {
            std::mem::take(&mut scene.velocities)
        };
        let spin = if scene.spins.is_empty() || !physics.rotation {
            vec![0.0; n]
        } else {
            std::mem::take(&mut scene.spins)
        };
        let radius = std::mem::take(&mut scene.radii);
        let inv_mass = radius.iter().map(|&r| 1.0 / m.mass(r)).collect();
        let inv_inertia = radius.iter().map(|&r| 1.0 / m.inertia(r)).collect();
        let core = Core {
            particles: Particles {
                id: (0..n as u32).collect(),
                pos,
                vel,
                spin,
                angle: vec![0.0; n],
                radius,
                inv_mass,
                inv_inertia,
                image: vec![[0; 2]; n],
                ref_pos,
                damp_impulse: Vec::new(),
            },
            settings: Settings {
                law: law_params(&m, &scene.damping),
                alpha: scene.damping.local,
                damping_flow: None,
                gravity: scene.gravity,
                periodic,
                len: [
                    periodic[0].map_or(0.0, |[lo, hi]| hi - lo),
                    periodic[1].map_or(0.0, |[lo, hi]| hi - lo),
                ],
                skin,
                time_step: scene.time_step,
                limits: scene.limits,
                neighbor: scene.neighbor,
                physics,
                convention: m.contact_convention,
                model: m.model,
                thickness: m.thickness,
            },
            clock: Clock {
                dt: 0.0,
                dt_prev: 0.0,
                time: 0.0,
                step: 0,
                rebuilds: 0,
                needs_rebuild: true,
            },
            walls,
            stats: StepStats::default(),
            energy: EnergyBalance::default(),
            initial_energy: None,
        };
        let mut sim = Simulation {
            engine: engine_for(&physics, m.contact_convention, m.model),
            n_walls_moving_at_start: core.has_external_input(),
            core,
            failed: None,
            seed: scene.seed,
        };
        sim.engine.rebuild(&mut sim.core);
        if let Some((i, partner, ratio)) = sim.engine.first_excessive_overlap(&sim.core) {
            return Err(DemError::ExcessiveOverlap {
                step: 0,
                time: 0.0,
                particle: sim.core.particles.id[i],
                partner,
                ratio,
                limit: sim.core.settings.limits.max_overlap_ratio,
            });
        }
        sim.update_dt()?;
        // dt_prev = 0 makes the first kick a half kick, v_(1/2) = v_0 + a_0 dt / 2:
        // the scene's velocities are those at t = 0 (the velocity-Verlet start).
        sim.core.clock.dt_prev = 0.0;
        Ok(sim)
    }

    /// Chooses the automatic time step, or checks the fixed one.
    fn update_dt(&mut self) -> Result<()> {
        let core = &mut self.core;
        let scan = self.engine.dt_scan(core);
        match core.settings.time_step {
            TimeStep::Fixed(dt) => {
                if dt > scan.critical.0 {
                    return Err(DemError::TimeStepTooLarge {
                        step: core.clock.step,
                        time: core.clock.time,
                        dt,
                        critical: scan.critical.0,
                        particle: core.particles.id[scan.critical.1],
                    });
                }
                core.clock.dt = dt;
            }
            TimeStep::Auto {
                factor,
                reference_pressure,
            } => {
                // The scan predicts whenever the step is automatic.
                let predicted = scan.predicted.map_or(f64::INFINITY, |p| p.0);
                let mut dt = factor * predicted;
                if !dt.is_finite() {
                    // No contact yet: one contact with an equal disk at the expected
                    // overlap (SPEC section 2).
                    dt = factor * self.engine.no_contact_period(core, reference_pressure);
                }
                if scan.max_speed > 0.0 {
                    // No particle may cross more than half the skin in one step.
                    dt = dt.min(0.5 * core.settings.skin / scan.max_speed);
                }
                let dt = if dt.is_finite() { dt } else { EMPTY_SCENE_DT };
                // Change only when the estimate leaves [dt / DT_SLACK, DT_GROWTH dt]:
                // every change of step perturbs the central-difference scheme (it is
                // symplectic only at constant dt), so the step does not follow each
                // fluctuation of the overlaps.
                if core.clock.dt == 0.0
                    || dt * DT_SLACK < core.clock.dt
                    || dt > DT_GROWTH * core.clock.dt
                {
                    core.clock.dt = dt;
                }
            }
        }
        Ok(())
    }

    /// Advances one step.
    pub fn step(&mut self) -> Result<()> {
        if let Some(e) = &self.failed {
            return Err(e.clone());
        }
        let result = self.step_inner();
        if let Err(e) = &result {
            self.failed = Some(e.clone());
        }
        result
    }

    fn step_inner(&mut self) -> Result<()> {
        let mut rebuilt = false;
        if self.core.clock.needs_rebuild {
            self.engine.rebuild(&mut self.core);
            rebuilt = true;
        }
        if self.core.clock.step > 0
            && (rebuilt
                || self
                    .core
                    .clock
                    .step
                    .is_multiple_of(self.core.settings.neighbor.dt_check_interval as u64))
        {
            self.update_dt()?;
        }
        self.engine.step(&mut self.core)?;
        let c = &mut self.core;
        c.clock.time += c.clock.dt;
        c.clock.step += 1;
        c.clock.dt_prev = c.clock.dt;
        if c.settings.physics.track_energy {
            let total = c.energy.total();
            let initial = *c.initial_energy.get_or_insert(total);
            if !self.n_walls_moving_at_start
                && !c.has_external_input()
                && initial > 0.0
                && total > initial * (1.0 + c.settings.limits.energy_growth)
            {
                return Err(DemError::EnergyGrowth {
                    step: c.clock.step - 1,
                    time: c.clock.time - c.clock.dt,
                    energy: total,
                    initial,
                    tolerance: c.settings.limits.energy_growth,
                });
            }
        }
        Ok(())
    }

    /// Advances `steps` steps, stopping at the first error.
    ///
    /// The steps run on a thread of rayon's pool (the calling thread if it is one):
    /// the parallel passes of each step are then joined by work stealing rather than
    /// each handed to the pool from outside and waited for, which for a thousand
    /// disks cost more than the step itself. A program that steps one step at a time
    /// gets the same by making its thread one of the pool's
    /// (`rayon::ThreadPoolBuilder::use_current_thread`, as the `granhet` command
    /// does). The results are the same bits either way.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        rayon::scope(|_| {
            for _ in 0..steps {
                self.step()?;
            }
            Ok(())
        })
    }

    /// The seed of the scene.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.core.n()
    }

    /// Whether there are no particles.
    pub fn is_empty(&self) -> bool {
        self.core.n() == 0
    }

    /// Steps taken.
    pub fn step_count(&self) -> u64 {
        self.core.clock.step
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.core.clock.time
    }

    /// The time step of the next step, s.
    pub fn dt(&self) -> f64 {
        self.core.clock.dt
    }

    /// The physics in force.
    pub fn physics(&self) -> crate::scene::Physics {
        self.core.settings.physics
    }

    /// Figures of the last step.
    pub fn stats(&self) -> StepStats {
        self.core.stats
    }

    /// Energy bookkeeping, when the scene tracks it.
    pub fn energy(&self) -> Option<EnergyBalance> {
        self.core
            .settings
            .physics
            .track_energy
            .then_some(self.core.energy)
    }

    /// Number of list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.core.clock.rebuilds
    }

    /// Number of pairs in the Verlet list.
    pub fn pair_count(&self) -> usize {
        self.engine.pair_count()
    }

    /// Bytes held by the state and the contact lists (capacity, not just length).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        let c = &self.core;
        let per = size_of::<u32>()
            + 3 * size_of::<[f64; 2]>()
            + 5 * size_of::<f64>()
            + size_of::<[i32; 2]>();
        per * c.particles.pos.capacity() + self.engine.heap_bytes()
    }

    /// The error that stopped the run, if any.
    pub fn failure(&self) -> Option<&DemError> {
        self.failed.as_ref()
    }

    fn by_id<T: Copy + Default>(&self, v: &[T]) -> Vec<T> {
        let mut out = vec![T::default(); v.len()];
        for (k, &id) in self.core.particles.id.iter().enumerate() {
            out[id as usize] = v[k];
        }
        out
    }

    /// Positions by particle id (scene order), m. Periodic positions are wrapped into
    /// the box at list rebuilds; see [`Simulation::images`].
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.by_id(&self.core.particles.pos)
    }

    /// Positions with periodic images unwrapped, by id, m.
    pub fn unwrapped_positions(&self) -> Vec<[f64; 2]> {
        let c = &self.core;
        let u: Vec<[f64; 2]> = c
            .particles
            .pos
            .iter()
            .zip(&c.particles.image)
            .map(|(x, im)| {
                [
                    x[0] + im[0] as f64 * c.settings.len[0],
                    x[1] + im[1] as f64 * c.settings.len[1],
                ]
            })
            .collect();
        self.by_id(&u)
    }

    /// Periodic images crossed, by id.
    pub fn images(&self) -> Vec<[i32; 2]> {
        self.by_id(&self.core.particles.image)
    }

    /// The periodic sides, as the scene gave them: the box the contact-based analyses
    /// need to take branch vectors across the sides (`hetero_analysis::PeriodicBox` has
    /// the same two intervals).
    pub fn periodic(&self) -> crate::scene::Periodic {
        crate::scene::Periodic {
            x: self.core.settings.periodic[0],
            y: self.core.settings.periodic[1],
        }
    }

    /// Half-step velocities by id, m/s.
    pub fn velocities(&self) -> Vec<[f64; 2]> {
        self.by_id(&self.core.particles.vel)
    }

    /// Half-step spins by id, rad/s.
    pub fn spins(&self) -> Vec<f64> {
        self.by_id(&self.core.particles.spin)
    }

    /// Rotation angles by id, rad.
    pub fn angles(&self) -> Vec<f64> {
        self.by_id(&self.core.particles.angle)
    }

    /// Net forces (contacts and gravity, before damping) of the last force evaluation
    /// by id, N: the forces the last step integrated (of the failed evaluation after
    /// a later step that stopped on a bad contact), zero until a first step has
    /// completed. They are summed from the contact list on each call (the same bits
    /// as the step's; the gravity term uses the current masses), so a call costs a
    /// pass over the contacts.
    pub fn forces(&self) -> Vec<[f64; 2]> {
        self.by_id(&self.net_forces().0)
    }

    /// Net torques of the last force evaluation by id, N m (zero without rotation and
    /// before the first step); see [`Simulation::forces`].
    pub fn torques(&self) -> Vec<f64> {
        self.by_id(&self.net_forces().1)
    }

    /// Net forces and torques in internal order.
    fn net_forces(&self) -> (Vec<[f64; 2]>, Vec<f64>) {
        let n = self.core.n();
        if self.core.clock.step == 0 {
            // No evaluation yet: the list exists but its slots hold no forces.
            return (vec![[0.0; 2]; n], vec![0.0; n]);
        }
        self.engine.net_forces(&self.core)
    }

    /// Radii by id, m.
    pub fn radii(&self) -> Vec<f64> {
        self.by_id(&self.core.particles.radius)
    }

    /// Masses by id, kg.
    pub fn masses(&self) -> Vec<f64> {
        let m: Vec<f64> = self
            .core
            .particles
            .inv_mass
            .iter()
            .map(|&im| 1.0 / im)
            .collect();
        self.by_id(&m)
    }

    /// The walls.
    pub fn walls(&self) -> &[WallState] {
        &self.core.walls
    }

    /// The out-of-plane thickness, m (masses, stresses).
    pub fn thickness(&self) -> f64 {
        self.core.settings.thickness
    }

    /// Sets the velocity of wall `index`, m/s.
    pub fn set_wall_velocity(&mut self, index: usize, velocity: [f64; 2]) -> Result<()> {
        let len = self.core.walls.len();
        let wall = self
            .core
            .walls
            .get_mut(index)
            .ok_or(DemError::IndexOutOfRange {
                what: "wall",
                index,
                len,
            })?;
        if !(velocity[0].is_finite() && velocity[1].is_finite()) {
            return Err(DemError::InvalidWall {
                index,
                field: "velocity",
                reason: "must be finite",
            });
        }
        wall.velocity = velocity;
        Ok(())
    }

    /// Every touching contact (disk–disk and disk–wall), sorted by `(i, partner)`.
    ///
    /// Across a periodic side, `j`'s image at `x_j + image * L` (positions as
    /// [`Simulation::positions`] gives them, `L` the periodic lengths) is the one `i`
    /// touches, and `point` lies on the segment from `x_i` to that image, `r_i -
    /// overlap/2` from `x_i`: near particle `i`, possibly just outside the box. Seen from
    /// `j` the point is `point - image * L`. So the branch vectors are
    /// `point - x_i` and `point - image * L - x_j`, and `x_j + image * L - x_i` from centre
    /// to centre (the minimum images whenever the box is wider than two diameters).
    pub fn contacts(&self) -> Vec<Contact> {
        self.engine.contacts(&self.core)
    }
}

/// The complete state of a [`Simulation`], for checkpoints: a simulation rebuilt from
/// it with [`Simulation::from_state`] continues bit for bit as the original would.
///
/// Per-particle arrays are in the engine's internal order (`id[k]` is the scene index
/// of internal particle `k`); the Verlet lists refer to internal indices. The only
/// derived data are `force` and `torque`, which the restore recomputes with the same
/// bits and checks.
#[derive(Debug, Clone, PartialEq)]
pub struct SimState {
    /// Scene index of each internal particle.
    pub id: Vec<u32>,
    /// Positions, m.
    pub pos: Vec<[f64; 2]>,
    /// Half-step velocities, m/s.
    pub vel: Vec<[f64; 2]>,
    /// Half-step spins, rad/s.
    pub spin: Vec<f64>,
    /// Rotation angles, rad.
    pub angle: Vec<f64>,
    /// Net forces of the last evaluation, N: derived from `lists`, carried for
    /// readers of a checkpoint; [`Simulation::from_state`] refuses values that
    /// differ from the lists' sum.
    pub force: Vec<[f64; 2]>,
    /// Net torques of the last evaluation, N m (derived, like `force`).
    pub torque: Vec<f64>,
    /// Radii, m.
    pub radius: Vec<f64>,
    /// Inverse masses, 1/kg.
    pub inv_mass: Vec<f64>,
    /// Inverse moments of inertia, 1/(kg m^2).
    pub inv_inertia: Vec<f64>,
    /// Periodic images crossed.
    pub image: Vec<[i32; 2]>,
    /// Positions at the last list rebuild, m.
    pub ref_pos: Vec<[f64; 2]>,
    /// Walls.
    pub walls: Vec<WallState>,
    /// Wall points at the last list rebuild, m.
    pub wall_ref_points: Vec<[f64; 2]>,
    /// Local-damping impulses of the previous step (empty without energy tracking).
    pub damp_impulse: Vec<[f64; 3]>,
    /// The contact law's coefficients.
    pub law: ContactLaw,
    /// Local damping coefficient.
    pub local_damping: f64,
    /// The mean flow local damping acts against (see
    /// [`Simulation::set_damping_flow`]); `None`: the absolute velocity.
    pub damping_flow: Option<[f64; 6]>,
    /// Gravity, m/s^2.
    pub gravity: [f64; 2],
    /// Periodic intervals.
    pub periodic: [Option<[f64; 2]>; 2],
    /// Verlet skin, m.
    pub skin: f64,
    /// Time-step choice.
    pub time_step: TimeStep,
    /// Safety limits.
    pub limits: Limits,
    /// Broadphase bookkeeping.
    pub neighbor: Neighbor,
    /// Physics in force.
    pub physics: Physics,
    /// Lever arms and history increment of frictional contacts.
    pub contact_convention: ContactConvention,
    /// The normal contact model.
    pub contact_model: ContactModel,
    /// Out-of-plane thickness, m.
    pub thickness: f64,
    /// Time step of the next step, s.
    pub dt: f64,
    /// Time step of the last step, s.
    pub dt_prev: f64,
    /// Simulated time, s.
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// List rebuilds so far (it times the Morton re-sorts).
    pub rebuilds: u64,
    /// Whether the next step starts with a list rebuild.
    pub needs_rebuild: bool,
    /// Figures of the last step.
    pub stats: StepStats,
    /// Energy bookkeeping.
    pub energy: EnergyBalance,
    /// Total energy at the first step, when tracked.
    pub initial_energy: Option<f64>,
    /// The scene's seed.
    pub seed: u64,
    /// Whether walls moved or gravity acted when the simulation was built.
    pub external_input_at_start: bool,
    /// The Verlet lists with their contact forces and histories.
    pub lists: ListState,
}

/// The contact law's coefficients in a [`SimState`], by name: the scene's
/// [`crate::scene::Material`] and [`crate::scene::Damping`] values the kernels read.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactLaw {
    /// Normal coefficient: Pa for Hertz, N/m for the linear model.
    pub kn: f64,
    /// Tangential coefficient, in the units of `kn`.
    pub ks: f64,
    /// Particle–particle friction coefficient.
    pub friction: f64,
    /// Particle–wall friction coefficient.
    pub wall_friction: f64,
    /// Hertz's viscous normal damping, 1/(m s).
    pub viscous_normal: f64,
    /// The linear model's normal critical damping ratio (zero for Hertz).
    pub normal_ratio: f64,
    /// The linear model's shear critical damping ratio (zero for Hertz).
    pub shear_ratio: f64,
    /// Rolling resistance, when the physics has it.
    pub rolling: Option<RollingResistance>,
}

impl Simulation {
    /// The complete state, for a checkpoint.
    pub fn state(&self) -> SimState {
        let c = &self.core;
        let (force, torque) = self.net_forces();
        SimState {
            id: c.particles.id.clone(),
            pos: c.particles.pos.clone(),
            vel: c.particles.vel.clone(),
            spin: c.particles.spin.clone(),
            angle: c.particles.angle.clone(),
            force,
            torque,
            radius: c.particles.radius.clone(),
            inv_mass: c.particles.inv_mass.clone(),
            inv_inertia: c.particles.inv_inertia.clone(),
            image: c.particles.image.clone(),
            ref_pos: c.particles.ref_pos.clone(),
            walls: c.walls.clone(),
            wall_ref_points: c.walls.iter().map(|w| w.ref_point).collect(),
            damp_impulse: c.particles.damp_impulse.clone(),
            law: {
                let l = &c.settings.law;
                ContactLaw {
                    kn: l.kn,
                    ks: l.ks,
                    friction: l.mu,
                    wall_friction: l.mu_wall,
                    viscous_normal: l.gamma_n,
                    normal_ratio: l.beta_n,
                    shear_ratio: l.beta_s,
                    rolling: c.settings.physics.rolling.then_some(RollingResistance {
                        stiffness: l.kr,
                        damping: l.gamma_r,
                        friction: l.mu_r,
                    }),
                }
            },
            local_damping: c.settings.alpha,
            damping_flow: c.settings.damping_flow,
            gravity: c.settings.gravity,
            periodic: c.settings.periodic,
            skin: c.settings.skin,
            time_step: c.settings.time_step,
            limits: c.settings.limits,
            neighbor: c.settings.neighbor,
            physics: c.settings.physics,
            contact_convention: c.settings.convention,
            contact_model: c.settings.model,
            thickness: c.settings.thickness,
            dt: c.clock.dt,
            dt_prev: c.clock.dt_prev,
            time: c.clock.time,
            step: c.clock.step,
            rebuilds: c.clock.rebuilds,
            needs_rebuild: c.clock.needs_rebuild,
            stats: c.stats,
            energy: c.energy,
            initial_energy: c.initial_energy,
            seed: self.seed,
            external_input_at_start: self.n_walls_moving_at_start,
            lists: self.engine.export_lists(&self.core),
        }
    }

    /// Rebuilds a simulation from a state taken with [`Simulation::state`]. Array
    /// lengths and list indices are checked; the values are trusted as the engine
    /// wrote them.
    pub fn from_state(s: SimState) -> Result<Self> {
        check_state_values(&s)?;
        let n = s.id.len();
        if s.wall_ref_points.len() != s.walls.len() {
            return Err(DemError::LengthMismatch {
                field: "wall_ref_points",
                got: s.wall_ref_points.len(),
                expected: s.walls.len(),
            });
        }
        let per_particle: [(&'static str, usize); 12] = [
            ("pos", s.pos.len()),
            ("vel", s.vel.len()),
            ("spin", s.spin.len()),
            ("angle", s.angle.len()),
            ("force", s.force.len()),
            ("torque", s.torque.len()),
            ("radius", s.radius.len()),
            ("inv_mass", s.inv_mass.len()),
            ("inv_inertia", s.inv_inertia.len()),
            ("image", s.image.len()),
            ("ref_pos", s.ref_pos.len()),
            (
                "damp_impulse",
                if s.damp_impulse.is_empty() {
                    n
                } else {
                    s.damp_impulse.len()
                },
            ),
        ];
        for (field, got) in per_particle {
            if got != n {
                return Err(DemError::LengthMismatch {
                    field,
                    got,
                    expected: n,
                });
            }
        }
        let mut seen = vec![false; n];
        for &i in &s.id {
            if (i as usize) >= n || seen[i as usize] {
                return Err(DemError::InvalidParameter {
                    field: "state.id",
                    value: i.to_string(),
                    reason: "ids must be a permutation of 0..n",
                });
            }
            seen[i as usize] = true;
        }
        let l = &s.lists;
        let np = l.pairs.len();
        let nw = l.wall_pairs.len();
        for (field, got, expected) in [
            ("lists.pair_shift", l.pair_shift.len(), np),
            ("lists.pair_force", l.pair_force.len(), np),
            ("lists.pair_torque", l.pair_torque.len(), np),
            ("lists.pair_history", l.pair_history.len(), np),
            ("lists.pair_normal_force", l.pair_normal_force.len(), np),
            ("lists.wall_force", l.wall_force.len(), nw),
            ("lists.wall_torque", l.wall_torque.len(), nw),
            ("lists.wall_history", l.wall_history.len(), nw),
            ("lists.wall_normal_force", l.wall_normal_force.len(), nw),
            (
                "lists.pair_rolling",
                l.pair_rolling.len(),
                if s.physics.rolling { np } else { 0 },
            ),
            (
                "lists.wall_rolling",
                l.wall_rolling.len(),
                if s.physics.rolling { nw } else { 0 },
            ),
        ] {
            if got != expected {
                return Err(DemError::LengthMismatch {
                    field,
                    got,
                    expected,
                });
            }
        }
        let bad_pair = l
            .pairs
            .iter()
            .any(|&[i, j]| i as usize >= n || j as usize >= n);
        let bad_wall = l
            .wall_pairs
            .iter()
            .any(|&[p, w]| p as usize >= n || w as usize >= s.walls.len());
        if bad_pair || bad_wall || l.pair_shift.iter().any(|&c| c > 8) {
            return Err(DemError::InvalidParameter {
                field: "state.lists",
                value: format!("{np} pairs, {nw} wall pairs"),
                reason: "a pair refers to a particle or wall that does not exist",
            });
        }
        // The gather index finds a particle's pairs as i by this order, and a rebuild
        // carries the histories over by merging on the whole key.
        let key = |k: usize| (l.pairs[k][0], l.pairs[k][1], l.pair_shift[k]);
        if l.pairs.iter().any(|&[i, j]| i >= j) || (1..np).any(|k| key(k - 1) >= key(k)) {
            return Err(DemError::InvalidParameter {
                field: "state.lists",
                value: format!("{np} pairs"),
                reason: "pairs must be listed by their first particle, then the second, then \
                         the image, each once, with i < j, as the engine builds them",
            });
        }
        let mut walls = s.walls.clone();
        for (w, r) in walls.iter_mut().zip(&s.wall_ref_points) {
            w.ref_point = *r;
        }
        let periodic = s.periodic;
        let core = Core {
            particles: Particles {
                id: s.id,
                pos: s.pos,
                vel: s.vel,
                spin: s.spin,
                angle: s.angle,
                radius: s.radius,
                inv_mass: s.inv_mass,
                inv_inertia: s.inv_inertia,
                image: s.image,
                ref_pos: s.ref_pos,
                damp_impulse: s.damp_impulse,
            },
            settings: Settings {
                law: LawParams {
                    kn: s.law.kn,
                    ks: s.law.ks,
                    mu: s.law.friction,
                    mu_wall: s.law.wall_friction,
                    gamma_n: s.law.viscous_normal,
                    beta_n: s.law.normal_ratio,
                    beta_s: s.law.shear_ratio,
                    kr: s.law.rolling.map_or(0.0, |r| r.stiffness),
                    gamma_r: s.law.rolling.map_or(0.0, |r| r.damping),
                    mu_r: s.law.rolling.map_or(0.0, |r| r.friction),
                },
                alpha: s.local_damping,
                damping_flow: s.damping_flow,
                gravity: s.gravity,
                periodic,
                len: [
                    periodic[0].map_or(0.0, |[lo, hi]| hi - lo),
                    periodic[1].map_or(0.0, |[lo, hi]| hi - lo),
                ],
                skin: s.skin,
                time_step: s.time_step,
                limits: s.limits,
                neighbor: s.neighbor,
                physics: s.physics,
                convention: s.contact_convention,
                model: s.contact_model,
                thickness: s.thickness,
            },
            clock: Clock {
                dt: s.dt,
                dt_prev: s.dt_prev,
                time: s.time,
                step: s.step,
                rebuilds: s.rebuilds,
                needs_rebuild: s.needs_rebuild,
            },
            walls,
            stats: s.stats,
            energy: s.energy,
            initial_energy: s.initial_energy,
        };
        let mut engine = engine_for(&s.physics, s.contact_convention, s.contact_model);
        engine.import_lists(&s.lists, n);
        let sim = Simulation {
            core,
            engine,
            failed: None,
            seed: s.seed,
            n_walls_moving_at_start: s.external_input_at_start,
        };
        // Forces and torques are not state: they are summed from the lists' slots
        // (see `Simulation::forces`). A checkpoint carries them for its readers; one
        // that disagrees with its own lists was edited, and is refused rather than
        // silently replaced.
        let (force, torque) = sim.net_forces();
        let same = |a: f64, b: f64| a.to_bits() == b.to_bits();
        if let Some(k) = (0..n)
            .find(|&k| !(same(force[k][0], s.force[k][0]) && same(force[k][1], s.force[k][1])))
        {
            return Err(DemError::InvalidParameter {
                field: "state.force",
                value: format!("particle {}: {:?}", sim.core.particles.id[k], s.force[k]),
                reason: "differs from the net force summed from the state's contact lists",
            });
        }
        if let Some(k) = (0..n).find(|&k| !same(torque[k], s.torque[k])) {
            return Err(DemError::InvalidParameter {
                field: "state.torque",
                value: format!("particle {}: {}", sim.core.particles.id[k], s.torque[k]),
                reason: "differs from the net torque summed from the state's contact lists \
                         (zero without rotation)",
            });
        }
        Ok(sim)
    }

    /// Sets the particle–particle friction coefficient from the next step on (for
    /// instance the test friction after a low-friction generation). Histories are
    /// kept; the new Coulomb limit applies at the next force evaluation.
    pub fn set_friction(&mut self, friction: f64) -> Result<()> {
        if !(friction.is_finite() && friction >= 0.0) {
            return Err(DemError::InvalidParameter {
                field: "material.friction",
                value: friction.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        if friction > 0.0 && !self.core.settings.physics.friction {
            return Err(DemError::InvalidParameter {
                field: "material.friction",
                value: friction.to_string(),
                reason: "the scene was built without friction physics (declare physics.friction)",
            });
        }
        self.core.settings.law.mu = friction;
        Ok(())
    }

    /// The particle–particle friction coefficient in force.
    pub fn friction(&self) -> f64 {
        self.core.settings.law.mu
    }

    /// Sets the local (Cundall) damping coefficient from the next step on, in [0, 1).
    pub fn set_local_damping(&mut self, alpha: f64) -> Result<()> {
        if !(alpha.is_finite() && (0.0..1.0).contains(&alpha)) {
            return Err(DemError::InvalidParameter {
                field: "damping.local",
                value: alpha.to_string(),
                reason: "must be in [0, 1)",
            });
        }
        self.core.settings.alpha = alpha;
        Ok(())
    }

    /// The local damping coefficient in force.
    pub fn local_damping(&self) -> f64 {
        self.core.settings.alpha
    }

    /// Sets the mean flow that local damping is measured against, from the next step
    /// on: `flow = [b_x, b_y, L_xx, L_xy, L_yx, L_yy]` gives the reference velocity
    /// `v_ref(x) = b + L x`, and the damping force on a disk becomes
    /// `-alpha |F_i| sign(v_i - v_ref_i(x))` per component (moments keep the absolute
    /// spin: a velocity gradient without rotation has no mean spin). This is YADE's
    /// damping of the fluctuation velocity in a deforming cell: the body force of
    /// local damping then resists the particles' departures from the affine motion
    /// instead of the motion itself, so it no longer loads the walls that drive the
    /// flow (SPEC section 2, biaxial item 4). `None` damps the absolute velocity.
    pub fn set_damping_flow(&mut self, flow: Option<[f64; 6]>) -> Result<()> {
        if let Some(l) = flow
            && l.iter().any(|x| !x.is_finite())
        {
            return Err(DemError::InvalidParameter {
                field: "damping.flow",
                value: format!("{l:?}"),
                reason: "must be finite",
            });
        }
        self.core.settings.damping_flow = flow;
        Ok(())
    }

    /// The mean flow local damping is measured against, if any.
    pub fn damping_flow(&self) -> Option<[f64; 6]> {
        self.core.settings.damping_flow
    }

    /// Sets the viscous normal damping coefficient (`damping.viscous_normal`) from the
    /// next step on. A positive value needs a scene built with viscous physics.
    pub fn set_viscous_damping(&mut self, gamma_n: f64) -> Result<()> {
        if !(gamma_n.is_finite() && gamma_n >= 0.0) {
            return Err(DemError::InvalidParameter {
                field: "damping.viscous_normal",
                value: gamma_n.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        if gamma_n > 0.0 && !self.core.settings.physics.viscous_damping {
            return Err(DemError::InvalidParameter {
                field: "damping.viscous_normal",
                value: gamma_n.to_string(),
                reason: "the scene was built without viscous damping physics \
                         (declare physics.viscous_damping)",
            });
        }
        self.core.settings.law.gamma_n = gamma_n;
        Ok(())
    }

    /// Moves every particle by `by_id[id]`, m (a small perturbation: velocities,
    /// contact histories and the Verlet list are kept; the list is rebuilt as usual
    /// once anything has moved half the skin since the last build).
    pub fn displace(&mut self, by_id: &[[f64; 2]]) -> Result<()> {
        let c = &mut self.core;
        if by_id.len() != c.n() {
            return Err(DemError::LengthMismatch {
                field: "displacements",
                got: by_id.len(),
                expected: c.n(),
            });
        }
        if let Some(d) = by_id
            .iter()
            .find(|d| !(d[0].is_finite() && d[1].is_finite()))
        {
            return Err(DemError::InvalidParameter {
                field: "displacements",
                value: format!("{d:?}"),
                reason: "must be finite",
            });
        }
        for k in 0..c.n() {
            let d = by_id[c.particles.id[k] as usize];
            c.particles.pos[k][0] += d[0];
            c.particles.pos[k][1] += d[1];
        }
        Ok(())
    }

    /// Multiplies every radius by `factor` (radius expansion of specimen generation);
    /// masses follow as `factor^2` and moments of inertia as `factor^4` (constant
    /// density). The Verlet list is rebuilt before the next step, which also
    /// re-evaluates the automatic time step; the skin is unchanged.
    pub fn scale_radii(&mut self, factor: f64) -> Result<()> {
        if !(factor.is_finite() && factor > 0.0) {
            return Err(DemError::InvalidParameter {
                field: "radius factor",
                value: factor.to_string(),
                reason: "must be finite and > 0",
            });
        }
        let c = &mut self.core;
        let (f2, f4) = (factor * factor, factor * factor * factor * factor);
        for k in 0..c.n() {
            c.particles.radius[k] *= factor;
            c.particles.inv_mass[k] /= f2;
            c.particles.inv_inertia[k] /= f4;
        }
        c.clock.needs_rebuild = true;
        Ok(())
    }

    /// The Love–Weber stress of the particles in `region = [x0, y0, x1, y1]`,
    /// tension positive, Pa: `sigma = (1 / (A t)) sum_p w_p sum_c (x_c - x_p) (x) f_c`,
    /// the sum over every contact c of particle p (walls included) with contact point
    /// `x_c` and force `f_c` on p, `A` the region's area, `t` the thickness, and `w_p`
    /// the fraction of p's disk inside the region [choice: disks cut by the region's
    /// edges count by area, so the estimate does not jump as centres cross them; the
    /// fraction is the product of the two axis-wise segment fractions, exact on edges
    /// and within a sliver's area at corners]. Entry `[a][b]` is `sum (x_c - x_p)_a
    /// f_b`; it is symmetric when every particle is torque-balanced.
    pub fn love_weber_stress(&self, region: [f64; 4]) -> Result<[[f64; 2]; 2]> {
        self.love_weber_stress_of(region, &self.contacts())
    }

    /// [`Simulation::love_weber_stress`] over `contacts`, the list
    /// [`Simulation::contacts`] returned for the current state (so one list serves
    /// several figures of a time-series row).
    pub fn love_weber_stress_of(
        &self,
        region: [f64; 4],
        contacts: &[Contact],
    ) -> Result<[[f64; 2]; 2]> {
        let [x0, y0, x1, y1] = region;
        if !(region.iter().all(|v| v.is_finite()) && x1 > x0 && y1 > y0) {
            return Err(DemError::InvalidParameter {
                field: "region",
                value: format!("{region:?}"),
                reason: "must be finite with x1 > x0 and y1 > y0",
            });
        }
        let c = &self.core;
        let n = c.n();
        // Weight by internal index.
        let weight: Vec<f64> = (0..n)
            .map(|k| {
                let [x, y] = c.particles.pos[k];
                let r = c.particles.radius[k];
                inside_fraction(x - x0, x1 - x, r) * inside_fraction(y - y0, y1 - y, r)
            })
            .collect();
        let mut by_id = vec![0usize; n];
        for (k, &id) in c.particles.id.iter().enumerate() {
            by_id[id as usize] = k;
        }
        let mut s = [[0.0f64; 2]; 2];
        let mut add = |k: usize, centre: [f64; 2], point: [f64; 2], f: [f64; 2]| {
            let w = weight[k];
            if w == 0.0 {
                return;
            }
            let arm = [point[0] - centre[0], point[1] - centre[1]];
            for a in 0..2 {
                for b in 0..2 {
                    s[a][b] += w * arm[a] * f[b];
                }
            }
        };
        for ct in contacts {
            let ki = by_id[ct.i as usize];
            add(ki, c.particles.pos[ki], ct.point, ct.force);
            if let Partner::Particle(j) = ct.j {
                let kj = by_id[j as usize];
                let xj = c.particles.pos[kj];
                // The contact point seen from j's own (unshifted) frame.
                let shift = [
                    ct.image[0] as f64 * c.settings.len[0],
                    ct.image[1] as f64 * c.settings.len[1],
                ];
                let point = [ct.point[0] - shift[0], ct.point[1] - shift[1]];
                add(kj, xj, point, [-ct.force[0], -ct.force[1]]);
            }
        }
        let vol = (x1 - x0) * (y1 - y0) * c.settings.thickness;
        Ok([
            [s[0][0] / vol, s[0][1] / vol],
            [s[1][0] / vol, s[1][1] / vol],
        ])
    }
}

/// Contact figures of a packing (SPEC section 2, the recorded row).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PackingSummary {
    /// Mechanical coordination number without rattlers (Thornton 2000):
    /// `(sum_p c_p - N_1) / (N - N_0 - N_1)`, `c_p` the contacts of particle p (walls
    /// included), `N_0` and `N_1` the particles with no contact and with one. 0 when
    /// every particle is a rattler.
    pub mechanical_coordination: f64,
    /// Particles with fewer than 2 contacts.
    pub rattlers: usize,
    /// Mean over touching contacts of overlap / d, `d = r_i + r_j` the pair's mean
    /// diameter (`2 r_i` against a wall); 0 without contacts.
    pub mean_overlap: f64,
    /// Largest overlap / d over touching contacts.
    pub max_overlap: f64,
}

impl PackingSummary {
    /// The summary of `contacts` (as [`Simulation::contacts`] returns them) among `n`
    /// particles of radii `radii` by scene id.
    pub fn of(contacts: &[Contact], radii_by_id: &[f64]) -> PackingSummary {
        let n = radii_by_id.len();
        let mut count = vec![0u32; n];
        let (mut sum, mut max) = (0.0f64, 0.0f64);
        for ct in contacts {
            let ri = radii_by_id[ct.i as usize];
            count[ct.i as usize] += 1;
            let d = match ct.j {
                Partner::Particle(j) => {
                    count[j as usize] += 1;
                    ri + radii_by_id[j as usize]
                }
                Partner::Wall(_) => 2.0 * ri,
            };
            let o = ct.overlap / d;
            sum += o;
            max = max.max(o);
        }
        let n0 = count.iter().filter(|&&c| c == 0).count();
        let n1 = count.iter().filter(|&&c| c == 1).count();
        let total: u64 = count.iter().map(|&c| u64::from(c)).sum();
        let active = n - n0 - n1;
        PackingSummary {
            mechanical_coordination: if active == 0 {
                0.0
            } else {
                (total - n1 as u64) as f64 / active as f64
            },
            rattlers: n0 + n1,
            mean_overlap: if contacts.is_empty() {
                0.0
            } else {
                sum / contacts.len() as f64
            },
            max_overlap: max,
        }
    }
}

/// Fraction of a disk of radius `r` between two parallel lines at signed distances
/// `a` (below) and `b` (above) from its centre, positive inside.
fn inside_fraction(a: f64, b: f64, r: f64) -> f64 {
    // Fraction of the disk on the far side of a chord at distance d >= 0.
    fn cap(d: f64, r: f64) -> f64 {
        if d >= r {
            return 0.0;
        }
        let u = d / r;
        (u.acos() - u * (1.0 - u * u).sqrt()) / std::f64::consts::PI
    }
    let out_a = if a >= 0.0 {
        cap(a, r)
    } else {
        1.0 - cap(-a, r)
    };
    let out_b = if b >= 0.0 {
        cap(b, r)
    } else {
        1.0 - cap(-b, r)
    };
    (1.0 - out_a - out_b).max(0.0)
}

/// The values of a restored state checked as a scene's are: finite positions and
/// velocities, positive radii and masses, unit wall normals, a law, time step, skin
/// and periodic box that the engine can run. A crafted or damaged checkpoint gets the
/// name of what is wrong instead of a run on nonsense.
fn check_state_values(s: &SimState) -> Result<()> {
    let bad = |field: &'static str, value: String, reason: &'static str| {
        Err(DemError::InvalidParameter {
            field,
            value,
            reason,
        })
    };
    let finite2 = |v: &[[f64; 2]]| v.iter().flatten().all(|x| x.is_finite());
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    for (field, ok) in [
        ("state.pos", finite2(&s.pos)),
        ("state.vel", finite2(&s.vel)),
        ("state.ref_pos", finite2(&s.ref_pos)),
        ("state.spin", finite(&s.spin)),
        ("state.angle", finite(&s.angle)),
    ] {
        if !ok {
            return bad(field, "non-finite".into(), "every value must be finite");
        }
    }
    if let Some(r) = s.radius.iter().find(|r| !(r.is_finite() && **r > 0.0)) {
        return bad(
            "state.radius",
            r.to_string(),
            "radii must be finite and > 0",
        );
    }
    if let Some(m) = s.inv_mass.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
        return bad(
            "state.inv_mass",
            m.to_string(),
            "inverse masses must be finite and > 0",
        );
    }
    if let Some(m) = s
        .inv_inertia
        .iter()
        .find(|m| !(m.is_finite() && **m >= 0.0))
    {
        return bad(
            "state.inv_inertia",
            m.to_string(),
            "inverse inertias must be finite and >= 0",
        );
    }
    for w in &s.walls {
        let n = (w.normal[0] * w.normal[0] + w.normal[1] * w.normal[1]).sqrt();
        if !((n - 1.0).abs() < 1e-9 && finite(&w.point) && finite(&w.velocity)) {
            return bad(
                "state.walls",
                format!("point {:?}, normal {:?}", w.point, w.normal),
                "wall points and velocities must be finite and normals unit vectors",
            );
        }
    }
    let l = &s.law;
    let non_negative = |x: f64| x.is_finite() && x >= 0.0;
    let runnable = l.kn.is_finite()
        && l.kn > 0.0
        && non_negative(l.ks)
        && non_negative(l.friction)
        && non_negative(l.wall_friction)
        && non_negative(l.viscous_normal);
    if !runnable {
        return bad(
            "state.law",
            format!(
                "kn {}, ks {}, friction {}, wall_friction {}, viscous_normal {}",
                l.kn, l.ks, l.friction, l.wall_friction, l.viscous_normal
            ),
            "kn must be finite and > 0; ks, friction and damping finite and >= 0",
        );
    }
    for (field, ratio) in [
        ("state.law.normal_ratio", l.normal_ratio),
        ("state.law.shear_ratio", l.shear_ratio),
    ] {
        if !non_negative(ratio) {
            return bad(field, ratio.to_string(), "must be finite and >= 0");
        }
    }
    match (s.physics.rolling, l.rolling) {
        (true, Some(r))
            if r.stiffness.is_finite()
                && r.stiffness > 0.0
                && non_negative(r.damping)
                && non_negative(r.friction)
                && s.physics.friction
                && s.physics.rotation => {}
        (false, None) => {}
        (_, r) => {
            return bad(
                "state.law.rolling",
                format!("{r:?} with rolling physics {}", s.physics.rolling),
                "rolling physics needs its parameters (stiffness > 0, damping and friction \
                 >= 0), friction and rotation; no rolling physics, none",
            );
        }
    }
    if s.contact_convention == ContactConvention::Lammps
        && (s.contact_model != ContactModel::Hertz || s.physics.rolling)
    {
        return bad(
            "state.contact_convention",
            "lammps".into(),
            "the LAMMPS convention takes the Hertz model without rolling resistance",
        );
    }
    if !(s.local_damping.is_finite() && (0.0..1.0).contains(&s.local_damping)) {
        return bad(
            "state.local_damping",
            s.local_damping.to_string(),
            "must be in [0, 1)",
        );
    }
    if let Some(f) = s.damping_flow
        && !finite(&f)
    {
        return bad("state.damping_flow", format!("{f:?}"), "must be finite");
    }
    for b in s.periodic.iter().flatten() {
        if !(b[0].is_finite() && b[1].is_finite() && b[0] < b[1]) {
            return bad(
                "state.periodic",
                format!("{b:?}"),
                "bounds must be finite, lo < hi",
            );
        }
    }
    if !finite(&s.gravity) {
        return bad(
            "state.gravity",
            format!("{:?}", s.gravity),
            "must be finite",
        );
    }
    if !(s.skin.is_finite() && s.skin >= 0.0) {
        return bad("state.skin", s.skin.to_string(), "must be finite and >= 0");
    }
    if !(s.thickness.is_finite() && s.thickness > 0.0) {
        return bad(
            "state.thickness",
            s.thickness.to_string(),
            "must be finite and > 0",
        );
    }
    let ok_dt = |dt: f64| dt.is_finite() && dt >= 0.0;
    if !(ok_dt(s.dt) && ok_dt(s.dt_prev) && s.time.is_finite()) {
        return bad(
            "state.dt",
            format!("dt {}, previous {}, time {}", s.dt, s.dt_prev, s.time),
            "time steps must be finite and >= 0, the time finite",
        );
    }
    match s.time_step {
        TimeStep::Fixed(dt) if !(dt.is_finite() && dt > 0.0) => {
            return bad(
                "state.time_step",
                dt.to_string(),
                "a fixed step must be finite and > 0",
            );
        }
        TimeStep::Auto { factor, .. } if !(factor.is_finite() && factor > 0.0 && factor <= 1.0) => {
            return bad(
                "state.time_step",
                factor.to_string(),
                "the factor must be in (0, 1]",
            );
        }
        _ => {}
    }
    if let Some(k) = s.neighbor.skin
        && !(k.is_finite() && k >= 0.0)
    {
        return bad(
            "state.neighbor.skin",
            k.to_string(),
            "must be finite and >= 0",
        );
    }
    if !(s.limits.max_overlap_ratio.is_finite() && s.limits.max_overlap_ratio > 0.0) {
        return bad(
            "state.limits",
            s.limits.max_overlap_ratio.to_string(),
            "the overlap limit must be finite and > 0",
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Material, Wall, dense_periodic_packing};

    /// With a fixed step the scan sums each entry's current stiffness computed in
    /// vector lanes; with an automatic one it reads them from the per-pair buffer of
    /// the scalar code. Every entry's stiffness must be the scalar one, bit for bit
    /// (a change of one rounding in R* fails it), every pair's predicted and current
    /// stiffness from the automatic scan's lanes the scalar ones, and both scans the
    /// same critical step and particle, on a polydisperse packing with periodic pairs (x) and wall
    /// contacts (y), for Hertz and the linear model.
    #[test]
    fn scan_lanes_give_the_scalar_stiffnesses_and_critical_step() {
        for model in [ContactModel::Hertz, ContactModel::Linear] {
            // 48 x 30 disks: three chunks of the scan, so that pairs cross chunks.
            let mut scene = dense_periodic_packing(48, 30, 0.3, true);
            // Radii 0.0049-0.0051 m, so that R* differs from pair to pair.
            for (k, r) in scene.radii.iter_mut().enumerate() {
                *r = 0.0049 + 0.0002 * ((k * 7919 % 101) as f64 / 100.0);
            }
            scene.material = Material {
                model,
                ..scene.material
            };
            let [y0, y1] = scene.periodic.y.take().expect("periodic in y");
            // Walls a little inside the packing's rows, so that the bottom and top
            // rows touch them.
            let [x0, x1] = scene.periodic.x.expect("periodic in x");
            let w = Wall::rectangle(x0, y0 + 0.004, x1, y1 - 0.002);
            scene.walls = vec![w[0], w[1]];
            let mut sim = Simulation::new(scene).expect("valid scene");
            sim.run(30).expect("stable run");
            let (lanes, scalar) = sim.engine.entry_stiffness_both(&sim.core);
            assert_eq!(lanes.len(), scalar.len());
            for (e, (a, b)) in lanes.iter().zip(&scalar).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{model:?}, entry {e}: {a} against {b}"
                );
            }
            // Entries of every kind: pairs touching, pairs apart (stiffness 0), walls.
            assert!(scalar.iter().any(|&k| k > 0.0) && scalar.contains(&0.0));
            let (lanes, scalar) = sim.engine.predicted_stiffness_both(&sim.core);
            assert_eq!(lanes.len(), scalar.len());
            for (k, (a, b)) in lanes.iter().zip(&scalar).enumerate() {
                assert_eq!(
                    a.map(f64::to_bits),
                    b.map(f64::to_bits),
                    "{model:?}, pair {k}"
                );
            }
            // Pairs whose prediction differs from the current stiffness (closing).
            assert!(scalar.iter().any(|k| k[0] > k[1]));
            // Each particle's sum of the fixed-step scan, in its chunk with each pair
            // computed once, against the scalar stiffnesses entry by entry.
            let (lanes, scalar) = sim.engine.current_stiffness_both(&sim.core);
            assert!(lanes.len() > 1024, "{} disks", lanes.len());
            for (i, (a, b)) in lanes.iter().zip(&scalar).enumerate() {
                assert_eq!(
                    a.to_bits(),
                    b.to_bits(),
                    "{model:?}, particle {i}: {a} against {b}"
                );
            }
            let fixed = sim.engine.dt_scan(&sim.core);
            sim.core.settings.time_step = TimeStep::Auto {
                factor: 0.2,
                reference_pressure: None,
            };
            let auto = sim.engine.dt_scan(&sim.core);
            assert!(fixed.predicted.is_none() && auto.predicted.is_some());
            assert_eq!(
                fixed.critical.0.to_bits(),
                auto.critical.0.to_bits(),
                "{model:?}: {} against {}",
                fixed.critical.0,
                auto.critical.0
            );
            assert_eq!(fixed.critical.1, auto.critical.1, "{model:?}");
            assert!(fixed.critical.0.is_finite() && fixed.critical.0 > 0.0);
            assert!(sim.engine.pair_count() > 0);
            let contacts = sim.engine.contacts(&sim.core);
            assert!(contacts.iter().any(|c| matches!(c.j, Partner::Wall(_))));
        }
    }
}
