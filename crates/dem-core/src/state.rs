//! The simulation state as structure-of-arrays, in the engine's internal order
//! (particles are re-sorted along a Morton curve; `id` maps back to scene order).

use crate::contact::LawParams;
use crate::scene::{ContactConvention, ContactModel, Limits, Neighbor, Physics, TimeStep};

/// A wall's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallState {
    /// A point of the wall line, m.
    pub point: [f64; 2],
    /// Unit normal pointing into the domain.
    pub normal: [f64; 2],
    /// Velocity, m/s.
    pub velocity: [f64; 2],
    /// Force the particles exert on the wall at the last force evaluation, N.
    pub force: [f64; 2],
    /// Number of particles touching it at the last force evaluation.
    pub contacts: u32,
    /// Sum of the normal tangent stiffnesses `dF/d delta = 1.5 kn sqrt(r delta)` of
    /// its contacts at the last force evaluation, N/m (what a servo's gain needs).
    pub stiffness: f64,
    /// Where the point was at the last list rebuild.
    pub(crate) ref_point: [f64; 2],
}

/// Energy bookkeeping (SPEC section 2). All values in J, at the time of the last force
/// evaluation; dissipated and external-work terms are accumulated from the start.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyBalance {
    /// Translational kinetic energy at the step, `m v_(k-1/2) . v_(k+1/2) / 2`: the
    /// discrete kinetic energy whose sum with the elastic energy the central-difference
    /// scheme conserves exactly for linear springs (Hairer, Lubich and Wanner,
    /// Geometric Numerical Integration). It differs from `m |v_k|^2 / 2`, `v_k` the
    /// mean of the half steps, by `m |a|^2 dt^2 / 8`.
    pub kinetic_translation: f64,
    /// Rotational kinetic energy, in the same form.
    pub kinetic_rotation: f64,
    /// Elastic energy of the normal springs: `2/5 K delta^(5/2)` per contact (Hertz),
    /// `kn delta^2 / 2` (linear).
    pub elastic_normal: f64,
    /// Elastic energy of the tangential springs, `kt |DeltaS|^2 / 2` per contact.
    pub elastic_tangential: f64,
    /// Energy dissipated by Coulomb sliding.
    pub dissipated_friction: f64,
    /// Energy dissipated by local damping.
    pub dissipated_local_damping: f64,
    /// Energy dissipated by the contact dashpots: Hertz's viscous normal damping, the
    /// linear model's normal and shear dashpots.
    pub dissipated_viscous: f64,
    /// Work done on the particles by moving walls and gravity.
    pub external_work: f64,
    /// Energy the tangential springs gained without work: Eq. 2's tangential
    /// stiffness `ks sqrt(delta R*)` changes with the overlap at fixed `DeltaS_t`, and
    /// the history is projected onto the rotated tangent plane; neither is work of a
    /// force, so the law is not conservative by this amount (it can have either sign).
    pub tangential_coupling: f64,
    /// Elastic energy of the rolling springs, `k_roll xi^2 / 2` per contact.
    pub elastic_rolling: f64,
    /// Energy dissipated by rolling resistance, its sliders and dashpots together,
    /// with what rolling springs held when their contacts opened.
    pub dissipated_rolling: f64,
}

impl EnergyBalance {
    /// Kinetic plus elastic energy.
    pub fn mechanical(&self) -> f64 {
        self.kinetic_translation
            + self.kinetic_rotation
            + self.elastic_normal
            + self.elastic_tangential
            + self.elastic_rolling
    }

    /// Mechanical energy plus everything dissipated, minus external work and the
    /// tangential coupling term: constant in an exact integration.
    pub fn total(&self) -> f64 {
        self.mechanical()
            + self.dissipated_friction
            + self.dissipated_local_damping
            + self.dissipated_viscous
            + self.dissipated_rolling
            - self.external_work
            - self.tangential_coupling
    }
}

/// Figures of the last step, summed over fixed chunks so they do not depend on the
/// thread count.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StepStats {
    /// Touching disk–disk contacts.
    pub contacts: u64,
    /// Touching disk–wall contacts.
    pub wall_contacts: u64,
    /// Contacts (disk and wall) at the Coulomb limit.
    pub sliding: u64,
    /// Sum of normal force magnitudes over touching contacts, N.
    pub sum_normal_force: f64,
    /// Sum over particles of the magnitude of the net (unbalanced) force, N.
    pub sum_unbalanced_force: f64,
    /// Largest overlap / smaller radius.
    pub max_overlap_ratio: f64,
    /// Translational + rotational kinetic energy at the step, `m |v_k|^2 / 2` with
    /// `v_k` the mean of the two half-step velocities, J.
    pub kinetic_energy: f64,
}

impl StepStats {
    /// Mean unbalanced force over mean contact force (0 without contacts): the usual
    /// equilibrium measure of DEM codes.
    pub fn unbalanced_force_ratio(&self, particles: usize) -> f64 {
        let nc = self.contacts + self.wall_contacts;
        if nc == 0 || particles == 0 || self.sum_normal_force == 0.0 {
            return 0.0;
        }
        (self.sum_unbalanced_force / particles as f64) / (self.sum_normal_force / nc as f64)
    }
}

/// The particles' arrays, in the engine's order (re-sorted along a Morton curve at
/// some list rebuilds; `id` maps back to the scene's order).
#[derive(Debug, Clone)]
pub(crate) struct Particles {
    pub id: Vec<u32>,
    pub pos: Vec<[f64; 2]>,
    /// Velocities half a step before the next force evaluation (central difference).
    pub vel: Vec<[f64; 2]>,
    pub spin: Vec<f64>,
    pub angle: Vec<f64>,
    pub radius: Vec<f64>,
    pub inv_mass: Vec<f64>,
    pub inv_inertia: Vec<f64>,
    /// Periodic images crossed, per axis.
    pub image: Vec<[i32; 2]>,
    /// Positions at the last list rebuild.
    pub ref_pos: Vec<[f64; 2]>,
    /// Local-damping impulses `F_d dt` (x, y, moment) of the previous step, for the
    /// energy balance; empty unless the scene tracks energy.
    pub damp_impulse: Vec<[f64; 3]>,
}

impl Particles {
    pub fn count(&self) -> usize {
        self.pos.len()
    }

    /// Reorders every array: `perm[new] = old`.
    pub fn permute(&mut self, perm: &[u32]) {
        fn apply<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
            let old = std::mem::take(v);
            *v = perm.iter().map(|&k| old[k as usize]).collect();
        }
        apply(&mut self.id, perm);
        apply(&mut self.pos, perm);
        apply(&mut self.vel, perm);
        apply(&mut self.spin, perm);
        apply(&mut self.angle, perm);
        apply(&mut self.radius, perm);
        apply(&mut self.inv_mass, perm);
        apply(&mut self.inv_inertia, perm);
        apply(&mut self.image, perm);
        apply(&mut self.ref_pos, perm);
        if !self.damp_impulse.is_empty() {
            apply(&mut self.damp_impulse, perm);
        }
    }
}

/// What the scene (and the protocol, through `Simulation`'s setters) fixes between
/// steps: the contact law, damping, body forces, the domain, and the list and
/// time-step settings.
#[derive(Debug, Clone)]
pub(crate) struct Settings {
    pub law: LawParams,
    /// Local damping coefficient.
    pub alpha: f64,
    /// The mean flow local damping is measured against, `[b_x, b_y, L_xx, L_xy,
    /// L_yx, L_yy]` for `v_ref(x) = b + L x`; `None` damps the absolute velocity.
    pub damping_flow: Option<[f64; 6]>,
    pub gravity: [f64; 2],
    pub periodic: [Option<[f64; 2]>; 2],
    /// Lengths of the periodic intervals (0 on a bounded axis).
    pub len: [f64; 2],
    pub skin: f64,
    pub time_step: TimeStep,
    pub limits: Limits,
    pub neighbor: Neighbor,
    pub physics: Physics,
    /// Lever arms and history increment of frictional contacts (it chose the engine).
    pub convention: ContactConvention,
    /// The normal model (it chose the engine).
    pub model: ContactModel,
    pub thickness: f64,
}

/// Where the run is: the step sizes, time and counters.
#[derive(Debug, Clone)]
pub(crate) struct Clock {
    pub dt: f64,
    pub dt_prev: f64,
    pub time: f64,
    pub step: u64,
    pub rebuilds: u64,
    /// Whether the next step rebuilds the contact lists first.
    pub needs_rebuild: bool,
}

/// Everything but the contact lists, by purpose: the particles, the walls, the
/// settings, the clock, and what the last step and the run measured.
#[derive(Debug, Clone)]
pub(crate) struct Core {
    pub particles: Particles,
    pub walls: Vec<WallState>,
    pub settings: Settings,
    pub clock: Clock,
    pub stats: StepStats,
    pub energy: EnergyBalance,
    pub initial_energy: Option<f64>,
}

impl Core {
    pub fn n(&self) -> usize {
        self.particles.count()
    }

    /// Whether anything feeds energy into the scene.
    pub fn has_external_input(&self) -> bool {
        self.settings.gravity != [0.0, 0.0] || self.walls.iter().any(|w| w.velocity != [0.0, 0.0])
    }
}
