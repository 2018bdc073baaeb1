//! One step of the engine, specialised to the scene's physics.
//!
//! A step: contact forces per pair into the pair buffer (parallel over pairs) ->
//! checks -> wall forces -> gather per particle in a fixed order, local damping and
//! central-difference integration (parallel over particles) -> walls move.
//! Every sum runs sequentially inside chunks of fixed size whose results are combined
//! in chunk order, so results are bitwise identical for any thread count.

use rayon::prelude::*;

use crate::contact::geometry::{self as cgeom, PairGeometry};
use crate::contact::lanes::{LANES, PairIn, PairOut};
use crate::contact::normal::NormalModel;
use crate::contact::rolling::RollingModel;
use crate::contact::{
    self, Body, KernelOut, PairForce, RollOf, SlotOf, Spec, StepCtx, Store1, Store2, WallSlotOf,
};
use crate::error::{DemError, Partner, Result};
use crate::geometry::{self, WALL_BIT};
use crate::scene::TimeStep;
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
    /// Normal force magnitude, N (compression positive).
    pub normal_force: f64,
    /// Tangential force on i, N.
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
    fn export_lists(&self) -> ListState;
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
    /// Normal force magnitude, N.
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
    offsets: Vec<u32>,
    entries: Vec<u32>,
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
            offsets: vec![0],
            entries: Vec::new(),
        }
    }
}

/// A pair's histories kept across a list rebuild: `(i, j, image, tangential,
/// rolling)`.
type OldPair<S> = (u32, u32, u8, [f64; 2], RollOf<S>);

/// Sums of one chunk of a pass over contacts.
#[derive(Default, Clone, Copy)]
struct PassChunk {
    contacts: u64,
    sliding: u64,
    sum_fn: f64,
    max_ratio: f64,
    elastic_n: f64,
    elastic_t: f64,
    elastic_r: f64,
    slip: f64,
    slip_r: f64,
    viscous: f64,
    coupling: f64,
    first_bad: Option<usize>,
}

impl PassChunk {
    #[inline(always)]
    fn absorb(&mut self, out: &KernelOut, fn_mag: f64, f: [f64; 2], limit: f64, index: usize) {
        if out.ratio > 0.0 {
            self.contacts += 1;
            self.sum_fn += fn_mag.abs();
            self.max_ratio = self.max_ratio.max(out.ratio);
        }
        self.sliding += out.sliding as u64;
        self.elastic_n += out.elastic_n;
        self.elastic_t += out.elastic_t;
        self.elastic_r += out.elastic_r;
        self.slip += out.slip;
        self.slip_r += out.slip_r;
        self.viscous += out.viscous;
        self.coupling += out.coupling;
        if self.first_bad.is_none()
            && (out.ratio > limit || !(f[0].is_finite() && f[1].is_finite()))
        {
            self.first_bad = Some(index);
        }
    }

    /// Combines chunk results in chunk order (sequentially: the same bits for any
    /// thread count).
    fn fold(chunks: Vec<PassChunk>) -> PassChunk {
        let mut t = PassChunk::default();
        for o in chunks {
            t.contacts += o.contacts;
            t.sliding += o.sliding;
            t.sum_fn += o.sum_fn;
            t.max_ratio = t.max_ratio.max(o.max_ratio);
            t.elastic_n += o.elastic_n;
            t.elastic_t += o.elastic_t;
            t.elastic_r += o.elastic_r;
            t.slip += o.slip;
            t.slip_r += o.slip_r;
            t.viscous += o.viscous;
            t.coupling += o.coupling;
            t.first_bad = t.first_bad.or(o.first_bad);
        }
        t
    }
}

/// Sums of one chunk of the integration pass.
#[derive(Default, Clone, Copy)]
struct IntChunk {
    unbalanced: f64,
    ke_t: f64,
    ke_r: f64,
    ke_mean: f64,
    damping: f64,
    gravity_work: f64,
    max_disp2: f64,
    first_bad: Option<(usize, &'static str)>,
}

fn partner_rank(p: Partner) -> (u8, u32) {
    match p {
        Partner::Particle(j) => (0, j),
        Partner::Wall(w) => (1, w),
    }
}

fn key_cmp(a: (u32, Partner), b: (u32, Partner)) -> std::cmp::Ordering {
    (a.0, partner_rank(a.1)).cmp(&(b.0, partner_rank(b.1)))
}

fn key_lt(a: (u32, Partner), b: (u32, Partner)) -> bool {
    key_cmp(a, b) == std::cmp::Ordering::Less
}

#[inline(always)]
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[inline(always)]
fn body(core: &Core, i: usize, shift: [f64; 2]) -> Body {
    let x = core.pos[i];
    Body {
        x: [x[0] + shift[0], x[1] + shift[1]],
        v: core.vel[i],
        w: core.spin[i],
        r: core.radius[i],
        inv_m: core.inv_mass[i],
    }
}

/// Net force (contacts and gravity `m g`) and contact torque (0 without rotation) on
/// internal particle `i`, summed from the slots of the last pair pass in the gather
/// index's fixed order. The integration and [`ContactEngine::net_forces`] both call
/// it, so the forces a user reads are the bits that moved the particle; they are not
/// stored per particle (24 bytes per particle, and their writes each step).
#[inline(always)]
fn net_force<S: Spec>(
    i: usize,
    offsets: &[u32],
    entries: &[u32],
    slots: &[PairForce<S::Q>],
    wslots: &[WallSlotOf<S>],
    inv_mass: &[f64],
    g: [f64; 2],
) -> ([f64; 2], f64) {
    let mut f = [0.0f64; 2];
    let mut t = 0.0f64;
    for &e in &entries[offsets[i] as usize..offsets[i + 1] as usize] {
        if e & WALL_BIT != 0 {
            let s = &wslots[(e & !WALL_BIT) as usize];
            f[0] += s.f[0];
            f[1] += s.f[1];
            if S::ROTATION {
                t += s.t;
            }
        } else {
            let s = &slots[(e >> 1) as usize];
            // The j side gets the opposite force: flipping the sign bit is exact, and
            // `a + (-b)` is `a - b` bit for bit, so this branch-free sum is the
            // branching one's (the side bit is data, and mispredicted).
            let side = (e & 1) as usize;
            let flip = (side as u64) << 63;
            f[0] += f64::from_bits(s.f[0].to_bits() ^ flip);
            f[1] += f64::from_bits(s.f[1].to_bits() ^ flip);
            // Without rotation the torque stays 0 (a checkpoint's list torques of a
            // rotation-free scene are not read).
            if S::ROTATION {
                t += s.q.get()[side];
            }
        }
    }
    let m = 1.0 / inv_mass[i];
    f[0] += m * g[0];
    f[1] += m * g[1];
    (f, t)
}

/// One chunk of the pair pass: its pairs, their slots, and where it starts in the list.
struct PairChunk<'a, S: Spec> {
    core: &'a Core,
    limit: f64,
    slots: &'a mut [PairForce<S::Q>],
    hist: &'a mut [S::H],
    roll: &'a mut [RollOf<S>],
    ij: &'a [[u32; 2]],
    sh: &'a [u8],
    base: usize,
}

/// One chunk of the pair pass with the scalar kernel, energies included.
fn pair_chunk_scalar<S: Spec, const V: bool>(c: PairChunk<'_, S>, ctx: &StepCtx) -> PassChunk {
    let PairChunk {
        core,
        limit,
        slots,
        hist,
        roll,
        ij,
        sh,
        base,
    } = c;
    let mut acc = PassChunk::default();
    for k in 0..slots.len() {
        let [i, j] = ij[k];
        let s = geometry::shift_vector(sh[k], core.len);
        let a = body(core, i as usize, [0.0, 0.0]);
        let b = body(core, j as usize, s);
        // The kernel reads only the histories of its slot and writes all of it.
        let mut slot = SlotOf::<S> {
            h: hist[k],
            r: roll[k],
            ..Default::default()
        };
        let out =
            contact::kernel::<S, V, true>(&core.law, ctx, S::history_dt(ctx), &a, &b, &mut slot);
        acc.absorb(&out, slot.fn_mag, slot.f, limit, base + k);
        slots[k] = PairForce::of(&slot);
        hist[k] = slot.h;
        roll[k] = slot.r;
    }
    acc
}

/// One chunk of the pair pass with the lane kernel (no energies): the same bits as
/// [`pair_chunk_scalar`], in vector instructions where the processor has them. `hdt`
/// is the step the histories integrate over, [`Spec::history_dt`].
///
/// `unsafe` here only calls a function compiled for instructions the processor may
/// lack, right after asking the processor whether it has them (the library's one other
/// `unsafe`, outside the tests, is the allocator call of [`crate::memory`]).
#[allow(unsafe_code)]
fn pair_chunk_lanes<S: Spec, const V: bool>(c: PairChunk<'_, S>, hdt: f64) -> PassChunk {
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the processor has AVX-512F, checked on the line above.
            return unsafe { pair_chunk_avx512::<S, V>(c, hdt) };
        }
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the processor has AVX2, checked on the line above.
            return unsafe { pair_chunk_avx2::<S, V>(c, hdt) };
        }
    }
    pair_chunk_generic::<S, V>(c, hdt)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn pair_chunk_avx512<S: Spec, const V: bool>(c: PairChunk<'_, S>, hdt: f64) -> PassChunk {
    pair_chunk_generic::<S, V>(c, hdt)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn pair_chunk_avx2<S: Spec, const V: bool>(c: PairChunk<'_, S>, hdt: f64) -> PassChunk {
    pair_chunk_generic::<S, V>(c, hdt)
}

// Each lane index reads and writes several lane arrays and slices at once.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn pair_chunk_generic<S: Spec, const V: bool>(c: PairChunk<'_, S>, hdt: f64) -> PassChunk {
    let PairChunk {
        core,
        limit,
        slots,
        hist,
        roll,
        ij,
        sh,
        base,
    } = c;
    let mut acc = PassChunk::default();
    let mut p = PairIn::default();
    let mut o = PairOut::default();
    // Rolling displacements in and out (untouched without rolling resistance).
    let mut rolled = [0.0f64; LANES];
    for start in (0..slots.len()).step_by(LANES) {
        // A short last block leaves the lanes past `m` with the previous block's
        // inputs: they are computed and ignored.
        let m = LANES.min(slots.len() - start);
        for l in 0..m {
            let k = start + l;
            let [i, j] = ij[k];
            let (i, j) = (i as usize, j as usize);
            let s = geometry::shift_vector(sh[k], core.len);
            // `+ 0.0` and `+ s` as in `body`, so the bits are the scalar kernel's.
            let (xi, xj) = (core.pos[i], core.pos[j]);
            p.ax[l] = xi[0] + 0.0;
            p.ay[l] = xi[1] + 0.0;
            p.bx[l] = xj[0] + s[0];
            p.by[l] = xj[1] + s[1];
            if S::FRICTION || V {
                // Only friction and viscous damping depend on the velocities.
                let (vi, vj) = (core.vel[i], core.vel[j]);
                p.avx[l] = vi[0];
                p.avy[l] = vi[1];
                p.bvx[l] = vj[0];
                p.bvy[l] = vj[1];
            }
            p.ar[l] = core.radius[i];
            p.br[l] = core.radius[j];
            if S::ROTATION {
                p.aw[l] = core.spin[i];
                p.bw[l] = core.spin[j];
            }
            if V {
                p.aim[l] = core.inv_mass[i];
                p.bim[l] = core.inv_mass[j];
            }
            if S::FRICTION {
                let h = hist[k].get();
                p.hx[l] = h[0];
                p.hy[l] = h[1];
            }
            if S::R::ON {
                rolled[l] = roll[k].get();
            }
        }
        contact::lanes::pair_lanes::<S, V>(&core.law, hdt, limit, &p, &mut rolled, &mut o);
        // `PassChunk::absorb` without branches on the data and without the
        // energies: adding +0.0 leaves `sum_fn` (never -0.0) and `max_ratio` (never
        // below +0.0) as they are, so the bits are the same. The selects run over
        // all the lanes first, where they compile to vector blends; inside the
        // sequential loop below the compiler made the normal-force one a branch on
        // whether the pair touches, which callgrind's branch simulation found
        // mispredicted once in three pairs.
        let (mut sel_fn, mut sel_ratio) = ([0.0f64; LANES], [0.0f64; LANES]);
        for l in 0..LANES {
            let touching = o.ratio[l] > 0.0;
            sel_fn[l] = if touching { o.fnm[l].abs() } else { 0.0 };
            sel_ratio[l] = if touching { o.ratio[l] } else { 0.0 };
        }
        for l in 0..m {
            let slot = &mut slots[start + l];
            slot.f = [o.fx[l], o.fy[l]];
            slot.q.set([o.qi[l], o.qj[l]]);
            slot.fn_mag = o.fnm[l];
            hist[start + l].set([o.hx[l], o.hy[l]]);
            if S::R::ON {
                roll[start + l].set(rolled[l]);
            }
            acc.contacts += (o.ratio[l] > 0.0) as u64;
            acc.sum_fn += sel_fn[l];
            acc.max_ratio = acc.max_ratio.max(sel_ratio[l]);
            acc.sliding += o.sliding[l] as u64;
        }
        if acc.first_bad.is_none()
            && let Some(l) = (0..m).find(|&l| o.bad[l])
        {
            acc.first_bad = Some(base + start + l);
        }
    }
    acc
}

impl<S: Spec, const V: bool> Engine<S, V> {
    /// Wraps positions into the periodic box; returns the image change of each
    /// particle (`x_new = x_old - delta * L`), or `None` when nothing is periodic.
    fn wrap(core: &mut Core) -> Option<Vec<[i32; 2]>> {
        if core.periodic[0].is_none() && core.periodic[1].is_none() {
            return None;
        }
        let mut delta = vec![[0i32; 2]; core.n()];
        for axis in 0..2 {
            let Some([lo, hi]) = core.periodic[axis] else {
                continue;
            };
            let len = hi - lo;
            for (k, x) in core.pos.iter_mut().enumerate() {
                if x[axis] >= lo && x[axis] < hi {
                    continue;
                }
                let mut m = ((x[axis] - lo) / len).floor();
                let mut c = x[axis] - m * len;
                if c >= hi {
                    c -= len;
                    m += 1.0;
                }
                x[axis] = c;
                delta[k][axis] = m as i32;
                core.image[k][axis] += m as i32;
                core.ref_pos[k][axis] -= m * len;
            }
        }
        Some(delta)
    }
}

impl<S: Spec, const V: bool> Engine<S, V> {
    /// The geometry of pair `k` at the current positions.
    fn pair_geometry(&self, core: &Core, k: usize) -> PairGeometry {
        let [i, j] = self.ij[k];
        let s = geometry::shift_vector(self.shift[k], core.len);
        let (a, b) = (
            body(core, i as usize, [0.0, 0.0]),
            body(core, j as usize, s),
        );
        PairGeometry::new(a.x, a.r, b.x, b.r)
    }

    /// The error for a contact that failed the checks: overlap beyond the limit, or a
    /// non-finite force.
    fn bad_contact(
        &self,
        core: &Core,
        i: usize,
        partner: Partner,
        f: [f64; 2],
        k: usize,
        is_wall: bool,
    ) -> DemError {
        if !(f[0].is_finite() && f[1].is_finite()) {
            return DemError::NonFinite {
                step: core.step,
                time: core.time,
                particle: core.id[i],
                quantity: "contact force",
            };
        }
        let ratio = if is_wall {
            let (p, w) = self.wp[k];
            let wall = &core.walls[w as usize];
            let r = core.radius[p as usize];
            cgeom::wall_overlap(core.pos[p as usize], r, wall.point, wall.normal) / r
        } else {
            self.pair_geometry(core, k).ratio
        };
        DemError::ExcessiveOverlap {
            step: core.step,
            time: core.time,
            particle: core.id[i],
            partner,
            ratio,
            limit: core.limits.max_overlap_ratio,
        }
    }
}

impl<S: Spec, const V: bool> ContactEngine for Engine<S, V> {
    fn rebuild(&mut self, core: &mut Core) {
        let n = core.n();
        let delta = Self::wrap(core);
        // Old lists, keyed for the history transfer, in old internal indices. The
        // gather index and the pair forces go first, and the keys take exactly the
        // room they need: held beside the old lists, or grown by doubling, they
        // would set a run's peak memory.
        self.offsets = Vec::new();
        self.entries = Vec::new();
        self.slots = Vec::new();
        // A pair's histories: tangential, and rolling (zero-sized without it).
        let mut old: Vec<OldPair<S>> = Vec::new();
        let mut old_w: Vec<(u32, u32, [f64; 2], RollOf<S>)> = Vec::new();
        if S::FRICTION {
            let kept = |h: [f64; 2], r: RollOf<S>| h != [0.0, 0.0] || r.get() != 0.0;
            let roll = |k: usize| self.roll[k];
            old.reserve_exact(
                (0..self.ij.len())
                    .filter(|&k| kept(self.hist[k].get(), roll(k)))
                    .count(),
            );
            old_w.reserve_exact(self.wslots.iter().filter(|s| kept(s.h.get(), s.r)).count());
            for (k, &[i, j]) in self.ij.iter().enumerate() {
                let h = self.hist[k].get();
                if !kept(h, roll(k)) {
                    continue;
                }
                let mut code = self.shift[k];
                if let Some(d) = &delta {
                    let (sx, sy) = geometry::shift_offsets(code);
                    let (di, dj) = (d[i as usize], d[j as usize]);
                    let (sx, sy) = (sx + dj[0] - di[0], sy + dj[1] - di[1]);
                    if !(-1..=1).contains(&sx) || !(-1..=1).contains(&sy) {
                        continue;
                    }
                    code = geometry::shift_code(sx, sy);
                }
                old.push((i, j, code, h, roll(k)));
            }
            for (k, &(p, w)) in self.wp.iter().enumerate() {
                let (h, r) = (self.wslots[k].h.get(), self.wslots[k].r);
                if kept(h, r) {
                    old_w.push((p, w, h, r));
                }
            }
        }
        // The wraps' image changes (8 bytes per particle) served only the keys.
        drop(delta);
        // The old lists are no longer needed (their histories are in `old`): free
        // them before the new ones are built, so a rebuild does not hold two copies
        // of the per-pair state at once (it set the peak memory of a run).
        self.ij = Vec::new();
        self.shift = Vec::new();
        self.hist = Vec::new();
        self.roll = Vec::new();
        self.wp = Vec::new();
        self.wslots = Vec::new();
        let sort_now = core.neighbor.sort_interval > 0
            && core
                .rebuilds
                .is_multiple_of(core.neighbor.sort_interval as u64)
            && n > 1;
        if sort_now {
            let mean_d = 2.0 * core.radius.iter().sum::<f64>() / n as f64;
            let perm = geometry::morton_order(&core.pos, mean_d);
            core.permute(&perm);
            let mut inv = vec![0u32; n];
            for (new, &o) in perm.iter().enumerate() {
                inv[o as usize] = new as u32;
            }
            for e in old.iter_mut() {
                let (a, b) = (inv[e.0 as usize], inv[e.1 as usize]);
                if a < b {
                    *e = (a, b, e.2, e.3, e.4);
                } else {
                    // Seen from the other disk both histories change sign.
                    let mut r = e.4;
                    r.set(-r.get());
                    *e = (b, a, geometry::negate_shift(e.2), [-e.3[0], -e.3[1]], r);
                }
            }
            for e in old_w.iter_mut() {
                e.0 = inv[e.0 as usize];
            }
            old.sort_unstable_by_key(|x| (x.0, x.1, x.2));
            old_w.sort_unstable_by_key(|x| (x.0, x.1));
        }
        let pairs = geometry::disk_pairs(&core.pos, &core.radius, core.skin, core.periodic);
        let walls: Vec<([f64; 2], [f64; 2])> =
            core.walls.iter().map(|w| (w.point, w.normal)).collect();
        self.wp = geometry::wall_pairs(&core.pos, &core.radius, core.skin, &walls);
        self.ij = pairs.iter().map(|&(i, j, _)| [i, j]).collect();
        self.shift = pairs.iter().map(|&(_, _, s)| s).collect();
        drop(pairs);
        self.wslots = vec![WallSlotOf::<S>::default(); self.wp.len()];
        self.hist = vec![S::H::default(); self.ij.len()];
        self.roll = vec![RollOf::<S>::default(); self.ij.len()];
        if S::FRICTION {
            // Merge-join of two sorted key lists: histories survive the rebuild.
            let mut o = 0;
            for (k, (&[i, j], &s)) in self.ij.iter().zip(&self.shift).enumerate() {
                while o < old.len() && (old[o].0, old[o].1, old[o].2) < (i, j, s) {
                    o += 1;
                }
                if o < old.len() && (old[o].0, old[o].1, old[o].2) == (i, j, s) {
                    self.hist[k].set(old[o].3);
                    self.roll[k] = old[o].4;
                }
            }
            let mut o = 0;
            for (k, &(p, w)) in self.wp.iter().enumerate() {
                while o < old_w.len() && (old_w[o].0, old_w[o].1) < (p, w) {
                    o += 1;
                }
                if o < old_w.len() && (old_w[o].0, old_w[o].1) == (p, w) {
                    self.wslots[k].h.set(old_w[o].2);
                    self.wslots[k].r = old_w[o].3;
                }
            }
        }
        // The histories are in place: free the keys before the pair forces and the
        // gather index are allocated.
        drop(old);
        drop(old_w);
        self.slots = vec![PairForce::default(); self.ij.len()];
        let (offsets, entries) = geometry::gather_index(n, &self.ij, &self.wp);
        self.offsets = offsets;
        self.entries = entries;
        core.ref_pos.clone_from(&core.pos);
        for w in core.walls.iter_mut() {
            w.ref_point = w.point;
        }
        core.rebuilds += 1;
        core.needs_rebuild = false;
    }

    fn export_lists(&self) -> ListState {
        ListState {
            pairs: self.ij.clone(),
            pair_shift: self.shift.clone(),
            pair_force: self.slots.iter().map(|s| s.f).collect(),
            pair_torque: self.slots.iter().map(|s| s.q.get()).collect(),
            pair_history: self.hist.iter().map(|h| h.get()).collect(),
            pair_normal_force: self.slots.iter().map(|s| s.fn_mag).collect(),
            pair_rolling: if S::R::ON {
                self.roll.iter().map(|r| r.get()).collect()
            } else {
                Vec::new()
            },
            wall_pairs: self.wp.iter().map(|&(p, w)| [p, w]).collect(),
            wall_force: self.wslots.iter().map(|s| s.f).collect(),
            wall_torque: self.wslots.iter().map(|s| s.t).collect(),
            wall_history: self.wslots.iter().map(|s| s.h.get()).collect(),
            wall_normal_force: self.wslots.iter().map(|s| s.fn_mag).collect(),
            wall_rolling: if S::R::ON {
                self.wslots.iter().map(|s| s.r.get()).collect()
            } else {
                Vec::new()
            },
        }
    }

    fn import_lists(&mut self, l: &ListState, n: usize) {
        self.ij.clone_from(&l.pairs);
        self.shift.clone_from(&l.pair_shift);
        self.slots = (0..l.pairs.len())
            .map(|k| {
                let mut s = PairForce::<S::Q> {
                    f: l.pair_force[k],
                    fn_mag: l.pair_normal_force[k],
                    ..Default::default()
                };
                s.q.set(l.pair_torque[k]);
                s
            })
            .collect();
        self.hist = l
            .pair_history
            .iter()
            .map(|&h| {
                let mut x = S::H::default();
                x.set(h);
                x
            })
            .collect();
        // Rolling displacements are read where the engine has them (the state's
        // lengths are checked against the physics before).
        let rolled = |v: &[f64], k: usize| {
            let mut r = RollOf::<S>::default();
            r.set(v.get(k).copied().unwrap_or(0.0));
            r
        };
        self.roll = (0..l.pairs.len())
            .map(|k| rolled(&l.pair_rolling, k))
            .collect();
        self.wp = l.wall_pairs.iter().map(|&[p, w]| (p, w)).collect();
        self.wslots = (0..l.wall_pairs.len())
            .map(|k| {
                let mut s = WallSlotOf::<S> {
                    f: l.wall_force[k],
                    t: l.wall_torque[k],
                    fn_mag: l.wall_normal_force[k],
                    r: rolled(&l.wall_rolling, k),
                    ..Default::default()
                };
                s.h.set(l.wall_history[k]);
                s
            })
            .collect();
        let (offsets, entries) = geometry::gather_index(n, &self.ij, &self.wp);
        self.offsets = offsets;
        self.entries = entries;
    }

    fn step(&mut self, core: &mut Core) -> Result<()> {
        let dt = core.dt;
        let law = core.law;
        let limit = core.limits.max_overlap_ratio;
        let track = core.physics.track_energy;
        let ctx = StepCtx {
            dt,
            dt_prev: core.dt_prev,
            track,
        };
        // 1. Contact forces at the current positions with the half-step velocities.
        let core_ref: &Core = core;
        let pair_sum = PassChunk::fold(
            self.slots
                .par_chunks_mut(CHUNK)
                .zip(self.hist.par_chunks_mut(CHUNK))
                .zip(self.roll.par_chunks_mut(CHUNK))
                .zip(self.ij.par_chunks(CHUNK))
                .zip(self.shift.par_chunks(CHUNK))
                .enumerate()
                .map(|(c, ((((slots, hist), roll), ij), sh))| {
                    let chunk = PairChunk {
                        core: core_ref,
                        limit,
                        slots,
                        hist,
                        roll,
                        ij,
                        sh,
                        base: c * CHUNK,
                    };
                    if track {
                        pair_chunk_scalar::<S, V>(chunk, &ctx)
                    } else {
                        pair_chunk_lanes::<S, V>(chunk, S::history_dt(&ctx))
                    }
                })
                .collect(),
        );
        let walls = &core_ref.walls;
        let wall_sum = PassChunk::fold(
            self.wslots
                .par_chunks_mut(CHUNK)
                .zip(self.wp.par_chunks(CHUNK))
                .enumerate()
                .map(|(c, (slots, wp))| {
                    let mut acc = PassChunk::default();
                    for k in 0..slots.len() {
                        let (p, w) = wp[k];
                        let wall = &walls[w as usize];
                        let a = body(core_ref, p as usize, [0.0, 0.0]);
                        let slot = &mut slots[k];
                        let out = contact::wall::<S, V>(
                            &law,
                            &ctx,
                            &a,
                            wall.point,
                            wall.normal,
                            wall.velocity,
                            slot,
                        );
                        acc.absorb(&out, slot.fn_mag, slot.f, limit, c * CHUNK + k);
                    }
                    acc
                })
                .collect(),
        );
        // 2. Checks, before anything moves.
        if let Some(k) = pair_sum.first_bad {
            let [i, j] = self.ij[k];
            return Err(self.bad_contact(
                core,
                i as usize,
                Partner::Particle(core.id[j as usize]),
                self.slots[k].f,
                k,
                false,
            ));
        }
        if let Some(k) = wall_sum.first_bad {
            let (p, w) = self.wp[k];
            return Err(self.bad_contact(
                core,
                p as usize,
                Partner::Wall(w),
                self.wslots[k].f,
                k,
                true,
            ));
        }
        // 3. Forces on walls, and the work moving walls do on the particles.
        for w in core.walls.iter_mut() {
            w.force = [0.0, 0.0];
            w.contacts = 0;
            w.stiffness = 0.0;
        }
        let mut wall_work = 0.0;
        for (k, &(p, w)) in self.wp.iter().enumerate() {
            let slot = &self.wslots[k];
            if slot.fn_mag == 0.0 && slot.f == [0.0, 0.0] {
                continue;
            }
            let r = core.radius[p as usize];
            let wall = &mut core.walls[w as usize];
            wall.force[0] -= slot.f[0];
            wall.force[1] -= slot.f[1];
            wall.contacts += 1;
            wall.stiffness += S::N::stiffness_at_force(law.kn, r, slot.fn_mag);
            wall_work += (slot.f[0] * wall.velocity[0] + slot.f[1] * wall.velocity[1]) * dt;
        }
        // 4. Gather in a fixed order, damp, integrate (central difference).
        let dt_avg = 0.5 * (core.dt_prev + dt);
        if track && core.damp_impulse.len() != core.n() {
            core.damp_impulse = vec![[0.0; 3]; core.n()];
        }
        let alpha = core.alpha;
        let flow = core.damping_flow;
        let g = core.gravity;
        let rotation = core.physics.rotation;
        let int_sum = {
            let Core {
                pos,
                vel,
                spin,
                angle,
                radius: _,
                inv_mass,
                inv_inertia,
                ref_pos,
                damp_impulse,
                dt_prev,
                ..
            } = core;
            let dt_prev = *dt_prev;
            let n_chunks = pos.len().div_ceil(CHUNK);
            // Damping impulses of the previous step, for the energy identity below;
            // kept only when the scene tracks energy.
            let impulse_chunks: Vec<&mut [[f64; 3]]> = if track {
                damp_impulse.chunks_mut(CHUNK).collect()
            } else {
                (0..n_chunks).map(|_| &mut [][..]).collect()
            };
            let (inv_mass, inv_inertia, ref_pos) = (&*inv_mass, &*inv_inertia, &*ref_pos);
            let (offsets, entries) = (&self.offsets, &self.entries);
            let (slots, wslots) = (&self.slots, &self.wslots);
            let chunks: Vec<IntChunk> = (
                pos.par_chunks_mut(CHUNK),
                vel.par_chunks_mut(CHUNK),
                spin.par_chunks_mut(CHUNK),
                angle.par_chunks_mut(CHUNK),
                impulse_chunks.into_par_iter(),
            )
                .into_par_iter()
                .enumerate()
                .map(|(c, (pos, vel, spin, angle, impulse))| {
                    let mut acc = IntChunk::default();
                    for k in 0..pos.len() {
                        let i = c * CHUNK + k;
                        let (f, t) =
                            net_force::<S>(i, offsets, entries, slots, wslots, inv_mass, g);
                        let im = inv_mass[i];
                        let m = 1.0 / im;
                        acc.unbalanced += (f[0] * f[0] + f[1] * f[1]).sqrt();
                        let v = vel[k];
                        // Local damping opposes the velocity relative to the mean
                        // flow when one is set (the affine field the walls impose
                        // while shearing), the absolute velocity otherwise.
                        let vd = match flow {
                            None => v,
                            Some(l) => {
                                let x = pos[k];
                                [
                                    v[0] - (l[0] + l[2] * x[0] + l[3] * x[1]),
                                    v[1] - (l[1] + l[4] * x[0] + l[5] * x[1]),
                                ]
                            }
                        };
                        let fd = [
                            -alpha * f[0].abs() * sign(vd[0]),
                            -alpha * f[1].abs() * sign(vd[1]),
                        ];
                        let vn = [
                            v[0] + (f[0] + fd[0]) * im * dt_avg,
                            v[1] + (f[1] + fd[1]) * im * dt_avg,
                        ];
                        let vs = [0.5 * (v[0] + vn[0]), 0.5 * (v[1] + vn[1])];
                        // The balance uses m v_in.v_(k+1/2) / 2, the kinetic energy
                        // whose sum with the potential leapfrog conserves exactly for
                        // linear springs; the figure reported in `StepStats` is the
                        // positive m |v_k|^2 / 2 with v_k the mean of the half steps.
                        // They differ by m |a|^2 dt^2 / 8.
                        // v_in = v_(k+1/2) - a_k dt_k is v_(k-1/2) at constant step, and
                        // the virtual v_(-1/2) of the half-kick start.
                        acc.ke_mean += 0.5 * m * (vs[0] * vs[0] + vs[1] * vs[1]);
                        // Exact discrete identity of the scheme: with the kinetic energy
                        // above, the work of a force over step k is
                        // v_in . (F_k dt_k + F_(k-1) dt_(k-1)) / 2.
                        if track {
                            let vin = [
                                vn[0] - (f[0] + fd[0]) * im * dt,
                                vn[1] - (f[1] + fd[1]) * im * dt,
                            ];
                            acc.ke_t += 0.5 * m * (vin[0] * vn[0] + vin[1] * vn[1]);
                            let prev = impulse[k];
                            let now = [fd[0] * dt, fd[1] * dt];
                            acc.damping -=
                                0.5 * (vin[0] * (now[0] + prev[0]) + vin[1] * (now[1] + prev[1]));
                            acc.gravity_work +=
                                0.5 * m * (g[0] * vin[0] + g[1] * vin[1]) * (dt + dt_prev);
                            impulse[k][0] = now[0];
                            impulse[k][1] = now[1];
                        }
                        let x = pos[k];
                        let xn = [x[0] + vn[0] * dt, x[1] + vn[1] * dt];
                        if !(xn[0].is_finite()
                            && xn[1].is_finite()
                            && vn[0].is_finite()
                            && vn[1].is_finite())
                        {
                            acc.first_bad.get_or_insert((i, "position or velocity"));
                        }
                        vel[k] = vn;
                        pos[k] = xn;
                        let r0 = ref_pos[i];
                        let d2 = (xn[0] - r0[0]).powi(2) + (xn[1] - r0[1]).powi(2);
                        acc.max_disp2 = acc.max_disp2.max(d2);
                        if rotation {
                            let w = spin[k];
                            let ii = inv_inertia[i];
                            let (wn, w_in) = if S::ROTATION {
                                let td = -alpha * t.abs() * sign(w);
                                let wn = w + (t + td) * ii * dt_avg;
                                let w_in = wn - (t + td) * ii * dt;
                                if track {
                                    let now = td * dt;
                                    acc.damping -= 0.5 * w_in * (now + impulse[k][2]);
                                    impulse[k][2] = now;
                                }
                                (wn, w_in)
                            } else {
                                (w, w)
                            };
                            let ws = 0.5 * (w + wn);
                            acc.ke_r += 0.5 / ii * w_in * wn;
                            acc.ke_mean += 0.5 / ii * ws * ws;
                            spin[k] = wn;
                            angle[k] += wn * dt;
                        }
                    }
                    acc
                })
                .collect();
            let mut t = IntChunk::default();
            for o in chunks {
                t.unbalanced += o.unbalanced;
                t.ke_t += o.ke_t;
                t.ke_r += o.ke_r;
                t.ke_mean += o.ke_mean;
                t.damping += o.damping;
                t.gravity_work += o.gravity_work;
                t.max_disp2 = t.max_disp2.max(o.max_disp2);
                t.first_bad = t.first_bad.or(o.first_bad);
            }
            t
        };
        // 5. Walls move; the list goes stale when anything moved half the skin.
        let mut wall_disp2 = 0.0f64;
        for w in core.walls.iter_mut() {
            w.point[0] += w.velocity[0] * dt;
            w.point[1] += w.velocity[1] * dt;
            let d = [w.point[0] - w.ref_point[0], w.point[1] - w.ref_point[1]];
            wall_disp2 = wall_disp2.max(d[0] * d[0] + d[1] * d[1]);
        }
        let half = 0.5 * core.skin;
        core.needs_rebuild = int_sum.max_disp2.max(wall_disp2) > half * half;
        core.stats = StepStats {
            contacts: pair_sum.contacts,
            wall_contacts: wall_sum.contacts,
            sliding: pair_sum.sliding + wall_sum.sliding,
            sum_normal_force: pair_sum.sum_fn + wall_sum.sum_fn,
            sum_unbalanced_force: int_sum.unbalanced,
            max_overlap_ratio: pair_sum.max_ratio.max(wall_sum.max_ratio),
            kinetic_energy: int_sum.ke_mean,
        };
        if track {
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
        if let Some((i, quantity)) = int_sum.first_bad {
            return Err(DemError::NonFinite {
                step: core.step,
                time: core.time,
                particle: core.id[i],
                quantity,
            });
        }
        Ok(())
    }

    fn dt_scan(&self, core: &Core) -> DtScan {
        let kn = core.law.kn;
        let n = core.n();
        // Normal stiffness of a contact, from the normal model: `k_pred` at the
        // overlap its closing speed would reach (all of the pair's relative kinetic
        // energy stored in the spring), `k_act` at the current one. A pair's stiffness
        // is computed in the pair's own orientation (the same bits seen from either
        // disk) and summed per particle over the CSR entries in their fixed order.
        let predict = matches!(core.time_step, TimeStep::Auto { .. });
        // `closing` is 0 when nothing is predicted: the first number is then the
        // current stiffness too, and unused.
        let stiffness = S::N::scan_stiffness;
        let len = core.len;
        let (ij, shift) = (&self.ij, &self.shift);
        let stiffness_of = |k: usize| -> [f64; 2] {
            let [i, j] = ij[k];
            let s = geometry::shift_vector(shift[k], len);
            let a = body(core, i as usize, [0.0, 0.0]);
            let b = body(core, j as usize, s);
            let dx = [b.x[0] - a.x[0], b.x[1] - a.x[1]];
            let d = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
            let rstar = a.r * b.r / (a.r + b.r);
            if !predict {
                // The current stiffness needs no normal, closing speed or mass.
                return stiffness(kn, a.r + b.r - d, 0.0, rstar, 0.0);
            }
            let nrm = if d > 0.0 {
                [dx[0] / d, dx[1] / d]
            } else {
                [1.0, 0.0]
            };
            let closing = (a.v[0] - b.v[0]) * nrm[0] + (a.v[1] - b.v[1]) * nrm[1];
            let meff = 1.0 / (a.inv_m + b.inv_m);
            stiffness(kn, a.r + b.r - d, closing, rstar, meff)
        };
        // With an automatic step each pair's predicted stiffness takes a fifth root,
        // so it is computed once per pair into a buffer (16 bytes per pair, only in
        // such runs); with a fixed step the square roots are cheaper than the buffer.
        let kbuf: Vec<[f64; 2]> = if predict {
            (0..ij.len())
                .into_par_iter()
                .with_min_len(CHUNK)
                .map(stiffness_of)
                .collect()
        } else {
            Vec::new()
        };
        let kpair = |k: usize| -> [f64; 2] { if predict { kbuf[k] } else { stiffness_of(k) } };
        let kwall: Vec<[f64; 2]> = self
            .wp
            .iter()
            .map(|&(p, w)| {
                let a = body(core, p as usize, [0.0, 0.0]);
                let wall = &core.walls[w as usize];
                let dist = (a.x[0] - wall.point[0]) * wall.normal[0]
                    + (a.x[1] - wall.point[1]) * wall.normal[1];
                let closing = if predict {
                    -((a.v[0] - wall.velocity[0]) * wall.normal[0]
                        + (a.v[1] - wall.velocity[1]) * wall.normal[1])
                } else {
                    0.0
                };
                stiffness(kn, a.r - dist, closing, a.r, 1.0 / a.inv_m)
            })
            .collect();
        let (kpair, kwall) = (&kpair, &kwall);
        let chunks: Vec<(f64, usize, f64, usize, f64)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut best = (f64::INFINITY, 0usize, f64::INFINITY, 0usize, 0.0f64);
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let m = 1.0 / core.inv_mass[i];
                    let (mut k_pred, mut k_act) = (0.0f64, 0.0f64);
                    for &e in &self.entries[self.offsets[i] as usize..self.offsets[i + 1] as usize]
                    {
                        let k = if e & WALL_BIT != 0 {
                            kwall[(e & !WALL_BIT) as usize]
                        } else {
                            kpair((e >> 1) as usize)
                        };
                        k_pred += k[0];
                        k_act += k[1];
                    }
                    if predict {
                        let tp = (m / k_pred).sqrt();
                        if tp < best.0 {
                            best.0 = tp;
                            best.1 = i;
                        }
                    }
                    let tc = (2.0 * m / k_act).sqrt();
                    if tc < best.2 {
                        best.2 = tc;
                        best.3 = i;
                    }
                    let v = core.vel[i];
                    best.4 = best.4.max((v[0] * v[0] + v[1] * v[1]).sqrt());
                }
                best
            })
            .collect();
        let mut predicted = (f64::INFINITY, 0);
        let mut scan = DtScan {
            predicted: None,
            critical: (f64::INFINITY, 0),
            max_speed: 0.0,
        };
        for (tp, ip, tc, ic, v) in chunks {
            if tp < predicted.0 {
                predicted = (tp, ip);
            }
            if tc < scan.critical.0 {
                scan.critical = (tc, ic);
            }
            scan.max_speed = scan.max_speed.max(v);
        }
        for w in &core.walls {
            scan.max_speed = scan.max_speed.max(w.velocity[0].hypot(w.velocity[1]));
        }
        if predict {
            scan.predicted = Some(predicted);
        }
        scan
    }

    fn no_contact_period(&self, core: &Core, reference_pressure: Option<f64>) -> f64 {
        let (kn, t) = (core.law.kn, core.thickness);
        core.radius
            .iter()
            .zip(&core.inv_mass)
            .map(|(&r, &im)| {
                let rstar = 0.5 * r;
                let delta = match reference_pressure {
                    Some(p) => S::N::overlap_at_force(kn, rstar, p * 2.0 * r * t),
                    None => 0.01 * r,
                };
                (1.0 / S::N::stiffness_per_mass(im, kn, delta, rstar)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    fn first_excessive_overlap(&self, core: &Core) -> Option<(usize, Partner, f64)> {
        let limit = core.limits.max_overlap_ratio;
        let mut worst: Option<(u32, Partner, f64)> = None;
        let mut consider = |i: usize, partner: Partner, ratio: f64| {
            if ratio > limit {
                let key = (core.id[i], partner);
                let better = match worst {
                    None => true,
                    Some((wi, wp, _)) => key_lt(key, (wi, wp)),
                };
                if better {
                    worst = Some((core.id[i], partner, ratio));
                }
            }
        };
        for (k, &[i, j]) in self.ij.iter().enumerate() {
            let ratio = self.pair_geometry(core, k).ratio;
            let (ii, jj) = if core.id[i as usize] < core.id[j as usize] {
                (i as usize, j as usize)
            } else {
                (j as usize, i as usize)
            };
            consider(ii, Partner::Particle(core.id[jj]), ratio);
        }
        for &(p, w) in &self.wp {
            let wall = &core.walls[w as usize];
            let r = core.radius[p as usize];
            let delta = cgeom::wall_overlap(core.pos[p as usize], r, wall.point, wall.normal);
            consider(p as usize, Partner::Wall(w), delta / r);
        }
        worst.map(|(id, partner, ratio)| {
            let i = core.id.iter().position(|&x| x == id).unwrap_or(0);
            (i, partner, ratio)
        })
    }

    fn contacts(&self, core: &Core) -> Vec<Contact> {
        let mut out = Vec::new();
        for (k, &[i, j]) in self.ij.iter().enumerate() {
            let slot = &self.slots[k];
            if slot.f == [0.0, 0.0] && slot.fn_mag == 0.0 {
                continue;
            }
            let s = geometry::shift_vector(self.shift[k], core.len);
            let (a, b) = (
                body(core, i as usize, [0.0, 0.0]),
                body(core, j as usize, s),
            );
            let dx = [b.x[0] - a.x[0], b.x[1] - a.x[1]];
            let d = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
            let n = if d > 0.0 {
                [dx[0] / d, dx[1] / d]
            } else {
                [1.0, 0.0]
            };
            let overlap = a.r + b.r - d;
            let l = a.r - 0.5 * overlap;
            let ft = [
                slot.f[0] + slot.fn_mag * n[0],
                slot.f[1] + slot.fn_mag * n[1],
            ];
            let (sx, sy) = geometry::shift_offsets(self.shift[k]);
            let c = Contact {
                i: core.id[i as usize],
                j: Partner::Particle(core.id[j as usize]),
                point: [a.x[0] + l * n[0], a.x[1] + l * n[1]],
                normal: n,
                overlap,
                normal_force: slot.fn_mag,
                tangential_force: ft,
                force: slot.f,
                history: self.hist[k].get(),
                image: [sx, sy],
            };
            // Report each contact from its lower id, as scene users number them.
            let jid = core.id[j as usize];
            if c.i < jid {
                out.push(c);
            } else {
                out.push(Contact {
                    i: jid,
                    j: Partner::Particle(c.i),
                    normal: [-n[0], -n[1]],
                    tangential_force: [-ft[0], -ft[1]],
                    force: [-slot.f[0], -slot.f[1]],
                    history: [-c.history[0], -c.history[1]],
                    image: [-sx, -sy],
                    point: [c.point[0] - s[0], c.point[1] - s[1]],
                    ..c
                });
            }
        }
        for (k, &(p, w)) in self.wp.iter().enumerate() {
            let slot = &self.wslots[k];
            if slot.fn_mag == 0.0 && slot.f == [0.0, 0.0] {
                continue;
            }
            let wall = &core.walls[w as usize];
            let x = core.pos[p as usize];
            let r = core.radius[p as usize];
            let dist =
                (x[0] - wall.point[0]) * wall.normal[0] + (x[1] - wall.point[1]) * wall.normal[1];
            let overlap = r - dist;
            let n = [-wall.normal[0], -wall.normal[1]];
            let l = r - 0.5 * overlap;
            out.push(Contact {
                i: core.id[p as usize],
                j: Partner::Wall(w),
                point: [x[0] + l * n[0], x[1] + l * n[1]],
                normal: n,
                overlap,
                normal_force: slot.fn_mag,
                tangential_force: [
                    slot.f[0] + slot.fn_mag * n[0],
                    slot.f[1] + slot.fn_mag * n[1],
                ],
                force: slot.f,
                history: slot.h.get(),
                image: [0, 0],
            });
        }
        out.sort_by(|a, b| key_cmp((a.i, a.j), (b.i, b.j)).then(a.image.cmp(&b.image)));
        out
    }

    fn net_forces(&self, core: &Core) -> (Vec<[f64; 2]>, Vec<f64>) {
        (0..core.n())
            .map(|i| {
                net_force::<S>(
                    i,
                    &self.offsets,
                    &self.entries,
                    &self.slots,
                    &self.wslots,
                    &core.inv_mass,
                    core.gravity,
                )
            })
            .unzip()
    }

    fn pair_count(&self) -> usize {
        self.ij.len()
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
            + (self.offsets.capacity() + self.entries.capacity()) * 4
    }
}
