//! The public simulation object: builds the engine specialised to the scene, runs
//! steps, chooses and checks the time step, and answers questions about the state.

use crate::contact::{FrictionNoSpin, FrictionSpin, Frictionless, LawParams};
use crate::engine::{Contact, ContactEngine, Engine};
use crate::error::{DemError, Result};
use crate::scene::{Scene, TimeStep};
use crate::state::{Core, EnergyBalance, StepStats, WallState};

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
/// [`Simulation::velocities`] are the half-step velocities `v_(k-1/2)` after k steps. When a step fails its
/// checks (see [`DemError`]) it returns before anything moves, so positions and
/// velocities are those before the failing step (the failed force evaluation has
/// updated the contact histories and forces); every later call returns the same error.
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
            .field("step", &self.core.step)
            .field("time", &self.core.time)
            .field("dt", &self.core.dt)
            .field("physics", &self.core.physics)
            .finish()
    }
}

fn engine_for(friction: bool, rotation: bool, viscous: bool) -> Box<dyn ContactEngine> {
    match (friction, rotation, viscous) {
        (false, _, false) => Box::new(Engine::<Frictionless, false>::new()),
        (false, _, true) => Box::new(Engine::<Frictionless, true>::new()),
        (true, false, false) => Box::new(Engine::<FrictionNoSpin, false>::new()),
        (true, false, true) => Box::new(Engine::<FrictionNoSpin, true>::new()),
        (true, true, false) => Box::new(Engine::<FrictionSpin, false>::new()),
        (true, true, true) => Box::new(Engine::<FrictionSpin, true>::new()),
    }
}

impl Simulation {
    /// Validates the scene and prepares the first step. Initial overlaps beyond
    /// `limits.max_overlap_ratio` (coincident centres among them) are an error.
    pub fn new(scene: Scene) -> Result<Self> {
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
                    ref_point: w.point,
                }
            })
            .collect();
        let periodic = [scene.periodic.x, scene.periodic.y];
        let core = Core {
            id: (0..n as u32).collect(),
            pos: scene.positions.clone(),
            vel: if scene.velocities.is_empty() {
                vec![[0.0; 2]; n]
            } else {
                scene.velocities.clone()
            },
            spin: if scene.spins.is_empty() || !physics.rotation {
                vec![0.0; n]
            } else {
                scene.spins.clone()
            },
            angle: vec![0.0; n],
            force: vec![[0.0; 2]; n],
            torque: vec![0.0; n],
            radius: scene.radii.clone(),
            inv_mass: scene.radii.iter().map(|&r| 1.0 / m.mass(r)).collect(),
            inv_inertia: scene.radii.iter().map(|&r| 1.0 / m.inertia(r)).collect(),
            image: vec![[0; 2]; n],
            ref_pos: scene.positions.clone(),
            walls,
            damp_impulse: Vec::new(),
            law: LawParams {
                kn: m.kn,
                ks: m.ks,
                mu: m.friction,
                mu_wall: m.wall_friction,
                gamma_n: scene.damping.viscous_normal,
            },
            alpha: scene.damping.local,
            gravity: scene.gravity,
            periodic,
            len: [
                periodic[0].map_or(0.0, |[lo, hi]| hi - lo),
                periodic[1].map_or(0.0, |[lo, hi]| hi - lo),
            ],
            skin: if n == 0 { 1.0 } else { scene.skin() },
            time_step: scene.time_step,
            limits: scene.limits,
            neighbor: scene.neighbor,
            physics,
            thickness: m.thickness,
            dt: 0.0,
            dt_prev: 0.0,
            time: 0.0,
            step: 0,
            rebuilds: 0,
            needs_rebuild: true,
            stats: StepStats::default(),
            energy: EnergyBalance::default(),
            initial_energy: None,
        };
        let mut sim = Simulation {
            engine: engine_for(physics.friction, physics.rotation, physics.viscous_damping),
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
                particle: sim.core.id[i],
                partner,
                ratio,
                limit: sim.core.limits.max_overlap_ratio,
            });
        }
        sim.update_dt()?;
        // dt_prev = 0 makes the first kick a half kick, v_(1/2) = v_0 + a_0 dt / 2:
        // the scene's velocities are those at t = 0 (the velocity-Verlet start).
        sim.core.dt_prev = 0.0;
        Ok(sim)
    }

    /// Chooses the automatic time step, or checks the fixed one.
    fn update_dt(&mut self) -> Result<()> {
        let core = &mut self.core;
        let scan = self.engine.dt_scan(core);
        match core.time_step {
            TimeStep::Fixed(dt) => {
                if dt > scan.critical.0 {
                    return Err(DemError::TimeStepTooLarge {
                        step: core.step,
                        time: core.time,
                        dt,
                        critical: scan.critical.0,
                        particle: core.id[scan.critical.1],
                    });
                }
                core.dt = dt;
            }
            TimeStep::Auto {
                factor,
                reference_pressure,
            } => {
                let mut dt = factor * scan.predicted.0;
                if !dt.is_finite() {
                    // No contact yet: one contact with an equal disk at the expected
                    // overlap (SPEC section 2).
                    let (kn, t) = (core.law.kn, core.thickness);
                    dt = core
                        .radius
                        .iter()
                        .zip(&core.inv_mass)
                        .map(|(&r, &im)| {
                            let kk = kn * (0.5 * r).sqrt();
                            let delta = match reference_pressure {
                                Some(p) => (p * 2.0 * r * t / kk).powf(2.0 / 3.0),
                                None => 0.01 * r,
                            };
                            factor * (1.0 / (im * 1.5 * kk * delta.sqrt())).sqrt()
                        })
                        .fold(f64::INFINITY, f64::min);
                }
                if scan.max_speed > 0.0 {
                    // No particle may cross more than half the skin in one step.
                    dt = dt.min(0.5 * core.skin / scan.max_speed);
                }
                let dt = if dt.is_finite() { dt } else { EMPTY_SCENE_DT };
                // Change only when the estimate leaves [dt / DT_SLACK, DT_GROWTH dt]:
                // every change of step perturbs the central-difference scheme (it is
                // symplectic only at constant dt), so the step does not follow each
                // fluctuation of the overlaps.
                if core.dt == 0.0 || dt * DT_SLACK < core.dt || dt > DT_GROWTH * core.dt {
                    core.dt = dt;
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
        if self.core.needs_rebuild {
            self.engine.rebuild(&mut self.core);
            rebuilt = true;
        }
        if self.core.step > 0
            && (rebuilt
                || self
                    .core
                    .step
                    .is_multiple_of(self.core.neighbor.dt_check_interval as u64))
        {
            self.update_dt()?;
        }
        self.engine.step(&mut self.core)?;
        let c = &mut self.core;
        c.time += c.dt;
        c.step += 1;
        c.dt_prev = c.dt;
        if c.physics.track_energy {
            let total = c.energy.total();
            let initial = *c.initial_energy.get_or_insert(total);
            if !self.n_walls_moving_at_start
                && !c.has_external_input()
                && initial > 0.0
                && total > initial * (1.0 + c.limits.energy_growth)
            {
                return Err(DemError::EnergyGrowth {
                    step: c.step - 1,
                    time: c.time - c.dt,
                    energy: total,
                    initial,
                    tolerance: c.limits.energy_growth,
                });
            }
        }
        Ok(())
    }

    /// Advances `steps` steps, stopping at the first error.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step()?;
        }
        Ok(())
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
        self.core.step
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.core.time
    }

    /// The time step of the next step, s.
    pub fn dt(&self) -> f64 {
        self.core.dt
    }

    /// The physics in force.
    pub fn physics(&self) -> crate::scene::Physics {
        self.core.physics
    }

    /// Figures of the last step.
    pub fn stats(&self) -> StepStats {
        self.core.stats
    }

    /// Energy bookkeeping, when the scene tracks it.
    pub fn energy(&self) -> Option<EnergyBalance> {
        self.core.physics.track_energy.then_some(self.core.energy)
    }

    /// Number of list rebuilds so far.
    pub fn rebuilds(&self) -> u64 {
        self.core.rebuilds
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
            + 4 * size_of::<[f64; 2]>()
            + 6 * size_of::<f64>()
            + size_of::<[i32; 2]>();
        per * c.pos.capacity() + self.engine.heap_bytes()
    }

    /// The error that stopped the run, if any.
    pub fn failure(&self) -> Option<&DemError> {
        self.failed.as_ref()
    }

    fn by_id<T: Copy + Default>(&self, v: &[T]) -> Vec<T> {
        let mut out = vec![T::default(); v.len()];
        for (k, &id) in self.core.id.iter().enumerate() {
            out[id as usize] = v[k];
        }
        out
    }

    /// Positions by particle id (scene order), m. Periodic positions are wrapped into
    /// the box at list rebuilds; see [`Simulation::images`].
    pub fn positions(&self) -> Vec<[f64; 2]> {
        self.by_id(&self.core.pos)
    }

    /// Positions with periodic images unwrapped, by id, m.
    pub fn unwrapped_positions(&self) -> Vec<[f64; 2]> {
        let c = &self.core;
        let u: Vec<[f64; 2]> = c
            .pos
            .iter()
            .zip(&c.image)
            .map(|(x, im)| {
                [
                    x[0] + im[0] as f64 * c.len[0],
                    x[1] + im[1] as f64 * c.len[1],
                ]
            })
            .collect();
        self.by_id(&u)
    }

    /// Periodic images crossed, by id.
    pub fn images(&self) -> Vec<[i32; 2]> {
        self.by_id(&self.core.image)
    }

    /// Half-step velocities by id, m/s.
    pub fn velocities(&self) -> Vec<[f64; 2]> {
        self.by_id(&self.core.vel)
    }

    /// Half-step spins by id, rad/s.
    pub fn spins(&self) -> Vec<f64> {
        self.by_id(&self.core.spin)
    }

    /// Rotation angles by id, rad.
    pub fn angles(&self) -> Vec<f64> {
        self.by_id(&self.core.angle)
    }

    /// Net forces (contacts and gravity, before damping) by id, N.
    pub fn forces(&self) -> Vec<[f64; 2]> {
        self.by_id(&self.core.force)
    }

    /// Net torques by id, N m.
    pub fn torques(&self) -> Vec<f64> {
        self.by_id(&self.core.torque)
    }

    /// Radii by id, m.
    pub fn radii(&self) -> Vec<f64> {
        self.by_id(&self.core.radius)
    }

    /// Masses by id, kg.
    pub fn masses(&self) -> Vec<f64> {
        let m: Vec<f64> = self.core.inv_mass.iter().map(|&im| 1.0 / im).collect();
        self.by_id(&m)
    }

    /// The walls.
    pub fn walls(&self) -> &[WallState] {
        &self.core.walls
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
    pub fn contacts(&self) -> Vec<Contact> {
        self.engine.contacts(&self.core)
    }
}
