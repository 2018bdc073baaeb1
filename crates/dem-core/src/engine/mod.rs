//! One step of the engine, specialised to the scene's physics, as a pipeline of
//! stages, each in its module:
//!
//! 1. [`pairs`] and [`walls`]: contact forces per disk pair into the pair buffer
//!    (parallel over fixed chunks of pairs) and per disk–wall contact;
//! 2. [`pairs`]: checks (overlap limit, finite forces) before anything moves;
//! 3. [`walls`]: the forces on the walls, their servo stiffness, the work they do;
//! 4. [`integrate`]: per particle, the gather in a fixed order, local damping and
//!    central-difference integration (parallel over fixed chunks of particles);
//! 5. [`walls`]: the walls move; the lists go stale when anything moved half the
//!    skin, and [`neighbor`] rebuilds them (wrap, Morton re-sort, history transfer)
//!    before the next step.
//!
//! Beside the step: [`scan`] (the time step) and [`report`] (contacts and forces for
//! users). Every sum runs sequentially inside chunks of fixed size whose results are
//! combined in chunk order, so results are bitwise identical for any thread count.

mod integrate;
mod neighbor;
mod pairs;
mod report;
mod scan;
mod walls;

use crate::contact::{Body, PairForce, RollOf, Spec, StepCtx, WallSlotOf};
use crate::error::{Partner, Result};
use crate::geometry::Gather;
use crate::state::{Core, StepStats};

/// Fixed chunk length of every parallel loop (independent of the thread count).
const CHUNK: usize = 512;

/// A contact as reported to users, in scene ids.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Particle id.
    pub i: u32,
    /// What it touches.
    pub j: Partner,
    /// Contact point (middle of the overlap), m.
    pub point: [f64; 2],
    /// Unit normal from i towards j (or towards the wall).
    pub normal: [f64; 2],
    /// Overlap, m.
    pub overlap: f64,
    /// Normal force, N, compression positive: `-force . normal`, the component of the
    /// force the last step computed along the normal at the current positions (the
    /// step moved the particles after computing it; the kernel's own normal force at
    /// the positions before, not stored, differs by the force's turn over one step).
    /// For a wall contact, the kernel's normal force.
    pub normal_force: f64,
    /// Tangential force on i, N: `force + normal_force * normal`, perpendicular to
    /// `normal` up to rounding.
    pub tangential_force: [f64; 2],
    /// Total contact force on i, N.
    pub force: [f64; 2],
    /// Tangential displacement history of i relative to j, m.
    pub history: [f64; 2],
    /// Periodic image of j that i touches (offsets in box lengths).
    pub image: [i32; 2],
}

/// Smallest time-step scales found by a scan over the contact lists.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DtScan {
    /// min sqrt(m/k) with overlaps predicted from closing speeds, and its particle;
    /// `None` when the time step is fixed (only the automatic step uses it, and its
    /// fifth root per pair was half the cost of the scan).
    pub predicted: Option<(f64, usize)>,
    /// min sqrt(2 m / k) with current overlaps (the stability limit), and its particle.
    pub critical: (f64, usize),
    /// Largest particle or wall speed, m/s.
    pub max_speed: f64,
}

/// The contact lists and the passes over them, for one choice of physics.
pub(crate) trait ContactEngine: Send + Sync {
    fn rebuild(&mut self, core: &mut Core);
    /// The Verlet lists and their slots, for a checkpoint.
    fn export_lists(&self, core: &Core) -> ListState;
    /// Restores lists taken with [`ContactEngine::export_lists`] for `n` particles
    /// (indices already checked against `n`).
    fn import_lists(&mut self, lists: &ListState, n: usize);
    fn step(&mut self, core: &mut Core) -> Result<()>;
    fn dt_scan(&self, core: &Core) -> DtScan;
    /// `min_p sqrt(m_p / k_p)` over the particles with `k_p` the stiffness of one
    /// contact with an equal disk at the overlap `reference_pressure` gives it (or at
    /// 1 % of the radius): the time scale before any contact exists, s.
    fn no_contact_period(&self, core: &Core, reference_pressure: Option<f64>) -> f64;
    fn first_excessive_overlap(&self, core: &Core) -> Option<(usize, Partner, f64)>;
    fn contacts(&self, core: &Core) -> Vec<Contact>;
    /// Net forces (contacts and gravity, before local damping) and torques of the last
    /// pair pass, in internal order: the values the last integration used.
    fn net_forces(&self, core: &Core) -> (Vec<[f64; 2]>, Vec<f64>);
    fn pair_count(&self) -> usize;
    fn heap_bytes(&self) -> usize;
    /// The current stiffness of every contribution to a net force, in the gather's
    /// order, from the fixed-step scan's lanes and from the scalar code, for the
    /// tests.
    #[cfg(test)]
    fn entry_stiffness_both(&self, core: &Core) -> (Vec<f64>, Vec<f64>);
    /// Every pair's predicted and current stiffness from the automatic-step scan's
    /// lanes and from the scalar code, for the tests.
    #[cfg(test)]
    fn predicted_stiffness_both(&self, core: &Core) -> (Vec<[f64; 2]>, Vec<[f64; 2]>);
    /// Every particle's current stiffness sum from the fixed-step scan's chunks and
    /// from the scalar code entry by entry, for the tests.
    #[cfg(test)]
    fn current_stiffness_both(&self, core: &Core) -> (Vec<f64>, Vec<f64>);
}

/// The Verlet lists of an engine and the per-pair state they carry, in the engine's
/// internal particle order (a checkpoint stores them with the `id` map, so each
/// history is keyed by its two particles and the periodic image). Restoring the list
/// itself, not only the histories, keeps the pair order, hence every force sum, bit
/// for bit.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ListState {
    /// Disk pairs `[i, j]`, internal indices, `i < j` at the time of the rebuild.
    pub pairs: Vec<[u32; 2]>,
    /// Periodic image code of `j` per pair (4 = no shift).
    pub pair_shift: Vec<u8>,
    /// Contact force on `i`, N.
    pub pair_force: Vec<[f64; 2]>,
    /// Torques on `i` and `j`, N m (zero without rotation).
    pub pair_torque: Vec<[f64; 2]>,
    /// Tangential history of `i` relative to `j`, m (zero without friction).
    pub pair_history: Vec<[f64; 2]>,
    /// Normal force, N, as [`Contact::normal_force`] reports it: derived from
    /// `pair_force` and the positions when the lists are taken, and not read back
    /// (only its length is checked).
    pub pair_normal_force: Vec<f64>,
    /// Rolling displacement of `i` relative to `j`, m (empty without rolling
    /// resistance).
    pub pair_rolling: Vec<f64>,
    /// Disk–wall pairs `[particle, wall]`.
    pub wall_pairs: Vec<[u32; 2]>,
    /// Force on the particle, N.
    pub wall_force: Vec<[f64; 2]>,
    /// Torque on the particle, N m.
    pub wall_torque: Vec<f64>,
    /// Tangential history of the particle relative to the wall, m.
    pub wall_history: Vec<[f64; 2]>,
    /// Normal force magnitude, N.
    pub wall_normal_force: Vec<f64>,
    /// Rolling displacement of the particle relative to the wall, m (empty without
    /// rolling resistance).
    pub wall_rolling: Vec<f64>,
}

pub(crate) struct Engine<S: Spec, const V: bool> {
    ij: Vec<[u32; 2]>,
    shift: Vec<u8>,
    /// Per pair: the forces of the last pass.
    slots: Vec<PairForce<S::Q>>,
    /// Per pair: the tangential history, apart from the forces so that a rebuild can
    /// free the forces before it keys the histories.
    hist: Vec<S::H>,
    /// Per pair: the rolling displacement (zero-sized without rolling resistance).
    roll: Vec<RollOf<S>>,
    wp: Vec<(u32, u32)>,
    wslots: Vec<WallSlotOf<S>>,
    /// Which pair slots each particle's net force sums, in their fixed order.
    gather: Gather,
}

impl<S: Spec, const V: bool> Engine<S, V> {
    pub fn new() -> Self {
        Engine {
            ij: Vec::new(),
            shift: Vec::new(),
            slots: Vec::new(),
            hist: Vec::new(),
            roll: Vec::new(),
            wp: Vec::new(),
            wslots: Vec::new(),
            gather: Gather::default(),
        }
    }
}

#[inline(always)]
fn body(core: &Core, i: usize, shift: [f64; 2]) -> Body {
    let x = core.particles.pos[i];
    Body {
        x: [x[0] + shift[0], x[1] + shift[1]],
        v: core.particles.vel[i],
        w: core.particles.spin[i],
        r: core.particles.radius[i],
        inv_m: core.particles.inv_mass[i],
    }
}

impl<S: Spec, const V: bool> ContactEngine for Engine<S, V> {
    fn rebuild(&mut self, core: &mut Core) {
        self.rebuild_lists(core);
    }

    fn export_lists(&self, core: &Core) -> ListState {
        self.lists(core)
    }

    fn import_lists(&mut self, lists: &ListState, n: usize) {
        self.restore_lists(lists, n);
    }

    fn step(&mut self, core: &mut Core) -> Result<()> {
        let ctx = StepCtx {
            dt: core.clock.dt,
            dt_prev: core.clock.dt_prev,
            track: core.settings.physics.track_energy,
        };
        // 1. Contact forces at the current positions with the half-step velocities.
        let pair_sum = self.pair_pass(core, &ctx);
        let wall_sum = self.wall_pass(core, &ctx);
        // 2. Checks, before anything moves.
        self.check(core, &pair_sum, &wall_sum)?;
        // 3. Forces on walls, and the work moving walls do on the particles.
        let wall_work = self.load_walls(core);
        // 4. Gather in a fixed order, damp, integrate (central difference).
        let int_sum = self.integrate(core);
        // 5. Walls move; the list goes stale when anything moved half the skin.
        let wall_disp2 = walls::move_walls(core);
        let half = 0.5 * core.settings.skin;
        core.clock.needs_rebuild = int_sum.max_disp2.max(wall_disp2) > half * half;
        core.stats = StepStats {
            contacts: pair_sum.contacts,
            wall_contacts: wall_sum.contacts,
            sliding: pair_sum.sliding + wall_sum.sliding,
            sum_normal_force: pair_sum.sum_fn + wall_sum.sum_fn,
            sum_unbalanced_force: int_sum.unbalanced,
            max_overlap_ratio: pair_sum.max_ratio.max(wall_sum.max_ratio),
            kinetic_energy: int_sum.ke_mean,
        };
        if ctx.track {
            let e = &mut core.energy;
            e.kinetic_translation = int_sum.ke_t;
            e.kinetic_rotation = int_sum.ke_r;
            e.elastic_normal = pair_sum.elastic_n + wall_sum.elastic_n;
            e.elastic_tangential = pair_sum.elastic_t + wall_sum.elastic_t;
            e.elastic_rolling = pair_sum.elastic_r + wall_sum.elastic_r;
            e.dissipated_rolling += pair_sum.slip_r + wall_sum.slip_r;
            e.dissipated_friction += pair_sum.slip + wall_sum.slip;
            e.dissipated_viscous += pair_sum.viscous + wall_sum.viscous;
            e.dissipated_local_damping += int_sum.damping;
            e.external_work += wall_work + int_sum.gravity_work;
            e.tangential_coupling += pair_sum.coupling + wall_sum.coupling;
        }
        int_sum.check(core)
    }

    fn dt_scan(&self, core: &Core) -> DtScan {
        self.scan(core)
    }

    fn no_contact_period(&self, core: &Core, reference_pressure: Option<f64>) -> f64 {
        self.period_before_contact(core, reference_pressure)
    }

    fn first_excessive_overlap(&self, core: &Core) -> Option<(usize, Partner, f64)> {
        self.worst_overlap(core)
    }

    fn contacts(&self, core: &Core) -> Vec<Contact> {
        self.report_contacts(core)
    }

    fn net_forces(&self, core: &Core) -> (Vec<[f64; 2]>, Vec<f64>) {
        self.gathered_forces(core)
    }

    fn pair_count(&self) -> usize {
        self.ij.len()
    }

    #[cfg(test)]
    fn entry_stiffness_both(&self, core: &Core) -> (Vec<f64>, Vec<f64>) {
        Engine::entry_stiffness_both(self, core)
    }

    #[cfg(test)]
    fn predicted_stiffness_both(&self, core: &Core) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
        Engine::predicted_stiffness_both(self, core)
    }

    #[cfg(test)]
    fn current_stiffness_both(&self, core: &Core) -> (Vec<f64>, Vec<f64>) {
        Engine::current_stiffness_both(self, core)
    }

    fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.ij.capacity() * size_of::<[u32; 2]>()
            + self.shift.capacity()
            + self.slots.capacity() * size_of::<PairForce<S::Q>>()
            + self.hist.capacity() * size_of::<S::H>()
            + self.roll.capacity() * size_of::<RollOf<S>>()
            + self.wp.capacity() * size_of::<(u32, u32)>()
            + self.wslots.capacity() * size_of::<WallSlotOf<S>>()
            + self.gather.heap_bytes()
    }
}
