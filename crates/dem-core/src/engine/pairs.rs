//! Stage 1 and 2 of a step: the contact forces of every disk pair of the list into
//! the pair buffer, in chunks of fixed length in parallel, by the scalar kernel
//! (energies tracked) or the lane kernel; then the checks of every contact before
//! anything moves.

use rayon::prelude::*;

use super::{CHUNK, Engine, body};
use crate::contact::geometry::{self as cgeom, PairGeometry};
use crate::contact::lanes::{LANES, PairIn, PairOut};
use crate::contact::rolling::RollingModel;
use crate::contact::{self, KernelOut, PairForce, RollOf, SlotOf, Spec, StepCtx, Store1, Store2};
use crate::error::{DemError, Partner, Result};
use crate::geometry;
use crate::state::Core;

/// Sums of one chunk of a pass over contacts.
#[derive(Default, Clone, Copy)]
pub(super) struct PassChunk {
    pub contacts: u64,
    pub sliding: u64,
    pub sum_fn: f64,
    pub max_ratio: f64,
    pub elastic_n: f64,
    pub elastic_t: f64,
    pub elastic_r: f64,
    pub slip: f64,
    pub slip_r: f64,
    pub viscous: f64,
    pub coupling: f64,
    pub first_bad: Option<usize>,
}

impl PassChunk {
    #[inline(always)]
    pub(super) fn absorb(
        &mut self,
        out: &KernelOut,
        fn_mag: f64,
        f: [f64; 2],
        limit: f64,
        index: usize,
    ) {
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
    pub(super) fn fold(chunks: Vec<PassChunk>) -> PassChunk {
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
        let s = geometry::shift_vector(sh[k], core.settings.len);
        let a = body(core, i as usize, [0.0, 0.0]);
        let b = body(core, j as usize, s);
        // The kernel reads only the histories of its slot and writes all of it.
        let mut slot = SlotOf::<S> {
            h: hist[k],
            r: roll[k],
            ..Default::default()
        };
        let out = contact::kernel::<S, V, true>(
            &core.settings.law,
            ctx,
            S::history_dt(ctx),
            &a,
            &b,
            &mut slot,
        );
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
/// lack, right after asking the processor whether it has them (the library's other
/// `unsafe`, outside the tests, are the same dispatch in the time-step scan's
/// `with_vector_isa` and the allocator call of [`crate::memory`]).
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
    // Every particle array cut to the particle count and every pair array to the
    // chunk's length, in locals: one bounds check per index then covers all the
    // arrays it reads, and the lengths stay in registers (read through `core`, the
    // compiler reloaded them for every lane).
    let len = slots.len();
    let (ij, sh, hist, roll) = (&ij[..len], &sh[..len], &mut hist[..len], &mut roll[..len]);
    let parts = &core.particles;
    let n = parts.pos.len();
    let (pos, vel, radius) = (&parts.pos[..n], &parts.vel[..n], &parts.radius[..n]);
    let spin: &[f64] = if S::ROTATION { &parts.spin[..n] } else { &[] };
    let inv_mass: &[f64] = if V { &parts.inv_mass[..n] } else { &[] };
    // The nine periodic images' shift vectors, each computed as `shift_vector` does
    // (the same bits), looked up instead of decoded per pair.
    let shifts: [[f64; 2]; 9] =
        std::array::from_fn(|c| geometry::shift_vector(c as u8, core.settings.len));
    for start in (0..len).step_by(LANES) {
        // A short last block leaves the lanes past `m` with the previous block's
        // inputs: they are computed and ignored.
        let m = LANES.min(len - start);
        for l in 0..m {
            let k = start + l;
            let [i, j] = ij[k];
            let (i, j) = (i as usize, j as usize);
            let s = shifts[sh[k] as usize];
            // `+ 0.0` and `+ s` as in `body`, so the bits are the scalar kernel's.
            let (xi, xj) = (pos[i], pos[j]);
            p.ax[l] = xi[0] + 0.0;
            p.ay[l] = xi[1] + 0.0;
            p.bx[l] = xj[0] + s[0];
            p.by[l] = xj[1] + s[1];
            if S::FRICTION || V {
                // Only friction and viscous damping depend on the velocities.
                let (vi, vj) = (vel[i], vel[j]);
                p.avx[l] = vi[0];
                p.avy[l] = vi[1];
                p.bvx[l] = vj[0];
                p.bvy[l] = vj[1];
            }
            p.ar[l] = radius[i];
            p.br[l] = radius[j];
            if S::ROTATION {
                p.aw[l] = spin[i];
                p.bw[l] = spin[j];
            }
            if V {
                p.aim[l] = inv_mass[i];
                p.bim[l] = inv_mass[j];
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
        contact::lanes::pair_lanes::<S, V>(&core.settings.law, hdt, limit, &p, &mut rolled, &mut o);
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
    /// Stage 1: the contact forces of every pair at the current positions with the
    /// half-step velocities, and the chunks' sums.
    pub(super) fn pair_pass(&mut self, core: &Core, ctx: &StepCtx) -> PassChunk {
        let limit = core.settings.limits.max_overlap_ratio;
        let track = ctx.track;
        let core_ref: &Core = core;
        PassChunk::fold(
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
                        pair_chunk_scalar::<S, V>(chunk, ctx)
                    } else {
                        pair_chunk_lanes::<S, V>(chunk, S::history_dt(ctx))
                    }
                })
                .collect(),
        )
    }

    /// Stage 2: the first contact, disk or wall, whose overlap passed the limit or
    /// whose force is not finite, as an error; nothing has moved yet.
    pub(super) fn check(
        &self,
        core: &Core,
        pair_sum: &PassChunk,
        wall_sum: &PassChunk,
    ) -> Result<()> {
        if let Some(k) = pair_sum.first_bad {
            let [i, j] = self.ij[k];
            return Err(self.bad_contact(
                core,
                i as usize,
                Partner::Particle(core.particles.id[j as usize]),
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
        Ok(())
    }
    /// The geometry of pair `k` at the current positions.
    pub(super) fn pair_geometry(&self, core: &Core, k: usize) -> PairGeometry {
        let [i, j] = self.ij[k];
        let s = geometry::shift_vector(self.shift[k], core.settings.len);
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
                step: core.clock.step,
                time: core.clock.time,
                particle: core.particles.id[i],
                quantity: "contact force",
            };
        }
        let ratio = if is_wall {
            let (p, w) = self.wp[k];
            let wall = &core.walls[w as usize];
            let r = core.particles.radius[p as usize];
            cgeom::wall_overlap(core.particles.pos[p as usize], r, wall.point, wall.normal) / r
        } else {
            self.pair_geometry(core, k).ratio
        };
        DemError::ExcessiveOverlap {
            step: core.clock.step,
            time: core.clock.time,
            particle: core.particles.id[i],
            partner,
            ratio,
            limit: core.settings.limits.max_overlap_ratio,
        }
    }
}
