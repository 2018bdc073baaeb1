//! The disk–disk [`super::kernel`] over [`LANES`] pairs at once, for the steps that
//! do not track energy (all but diagnostic runs).
//!
//! Each lane runs the kernel itself, in its branch-free form: every lane computes its
//! pair as if the disks touched, and the lanes that are apart select zeros at the end.
//! Each lane's result is therefore bit for bit that of the scalar call: IEEE square
//! root and division are exactly rounded in vector and scalar units alike, and Rust
//! never fuses a multiply and an add. The tests below check it on random pairs of
//! every kind (apart, sticking, sliding, coincident, viscous). Written as a loop over
//! fixed-size lanes, the kernel compiles to vector instructions; the engine calls it
//! from functions compiled for AVX2 or AVX-512 where the processor has them.

use super::geometry::PairGeometry;
use super::rolling::RollingModel;
use super::{Body, LawParams, Slot, SlotOf, Spec, StepCtx, Store1, Store2};

/// Pairs per kernel call: two AVX-512 registers of f64, four of AVX2, so that
/// independent square roots and divisions overlap (16 ran 1.15x faster than 8 on the
/// LAMMPS comparison scene; 32 no faster than 16).
pub(crate) const LANES: usize = 16;

/// The two bodies of each lane's pair (`b` already shifted to the periodic image that
/// `a` meets) and the pair's tangential history (the rolling displacements travel
/// apart, so that engines without rolling do not carry them).
#[derive(Clone, Copy, Default, Debug)]
pub(crate) struct PairIn {
    pub ax: [f64; LANES],
    pub ay: [f64; LANES],
    pub avx: [f64; LANES],
    pub avy: [f64; LANES],
    pub aw: [f64; LANES],
    pub ar: [f64; LANES],
    pub aim: [f64; LANES],
    pub bx: [f64; LANES],
    pub by: [f64; LANES],
    pub bvx: [f64; LANES],
    pub bvy: [f64; LANES],
    pub bw: [f64; LANES],
    pub br: [f64; LANES],
    pub bim: [f64; LANES],
    pub hx: [f64; LANES],
    pub hy: [f64; LANES],
}

/// Each lane's slot contents and what the kernel reports besides the energies.
#[derive(Clone, Copy, Default)]
pub(crate) struct PairOut {
    /// Force on `a`, N.
    pub fx: [f64; LANES],
    pub fy: [f64; LANES],
    /// Torques on `a` and `b`, N m.
    pub qi: [f64; LANES],
    pub qj: [f64; LANES],
    /// New tangential history, m.
    pub hx: [f64; LANES],
    pub hy: [f64; LANES],
    /// Normal force magnitude, N.
    pub fnm: [f64; LANES],
    /// Overlap over the smaller radius (0 when apart).
    pub ratio: [f64; LANES],
    /// Whether the contact slides.
    pub sliding: [bool; LANES],
    /// Whether the overlap ratio exceeds the limit or the force is not finite.
    pub bad: [bool; LANES],
}

/// [`PairGeometry`] of each lane, field by field (arrays of one field vectorize).
#[derive(Clone, Copy, Default)]
struct GeometryLanes {
    dx0: [f64; LANES],
    dx1: [f64; LANES],
    d: [f64; LANES],
    rsum: [f64; LANES],
    apart: [bool; LANES],
    delta: [f64; LANES],
    ratio: [f64; LANES],
    rstar: [f64; LANES],
    n0: [f64; LANES],
    n1: [f64; LANES],
}

impl GeometryLanes {
    #[inline(always)]
    fn set(&mut self, l: usize, g: PairGeometry) {
        self.dx0[l] = g.dx[0];
        self.dx1[l] = g.dx[1];
        self.d[l] = g.d;
        self.rsum[l] = g.rsum;
        self.apart[l] = g.apart;
        self.delta[l] = g.delta;
        self.ratio[l] = g.ratio;
        self.rstar[l] = g.rstar;
        self.n0[l] = g.n[0];
        self.n1[l] = g.n[1];
    }

    #[inline(always)]
    fn get(&self, l: usize) -> PairGeometry {
        PairGeometry {
            dx: [self.dx0[l], self.dx1[l]],
            d: self.d[l],
            rsum: self.rsum[l],
            apart: self.apart[l],
            delta: self.delta[l],
            ratio: self.ratio[l],
            rstar: self.rstar[l],
            n: [self.n0[l], self.n1[l]],
        }
    }
}

/// [`super::kernel`] without energy terms, over all lanes (see the module comment).
/// `hdt` is the time the histories are integrated over, [`Spec::history_dt`] of the
/// step; `xi` holds the lanes' rolling displacements, replaced by the new ones (read
/// and written only when `S` has rolling resistance).
// Each lane index reads and writes a dozen lane arrays at once.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
pub(crate) fn pair_lanes<S: Spec, const V: bool>(
    law: &LawParams,
    hdt: f64,
    limit: f64,
    p: &PairIn,
    xi: &mut [f64; LANES],
    o: &mut PairOut,
) {
    // Without `TRACK` the kernel reads only `hdt` of the step.
    let ctx = StepCtx {
        dt: hdt,
        dt_prev: hdt,
        track: false,
    };
    // The geometry of every lane first, kept lane by lane in arrays.
    let mut geo = GeometryLanes::default();
    for l in 0..LANES {
        geo.set(
            l,
            PairGeometry::new([p.ax[l], p.ay[l]], p.ar[l], [p.bx[l], p.by[l]], p.br[l]),
        );
    }
    for l in 0..LANES {
        let g = geo.get(l);
        let a = Body {
            x: [p.ax[l], p.ay[l]],
            v: [p.avx[l], p.avy[l]],
            w: p.aw[l],
            r: p.ar[l],
            inv_m: p.aim[l],
        };
        let b = Body {
            x: [p.bx[l], p.by[l]],
            v: [p.bvx[l], p.bvy[l]],
            w: p.bw[l],
            r: p.br[l],
            inv_m: p.bim[l],
        };
        let mut slot = SlotOf::<S>::default();
        slot.h.set([p.hx[l], p.hy[l]]);
        if S::R::ON {
            slot.r.set(xi[l]);
        }
        let out = super::kernel_at::<S, V, false>(law, &ctx, hdt, &a, &b, &g, &mut slot);
        let Slot { f, q, h, r, fn_mag } = slot;
        let (q, h, r): ([f64; 2], [f64; 2], f64) = (q.get(), h.get(), r.get());
        o.fx[l] = f[0];
        o.fy[l] = f[1];
        o.qi[l] = q[0];
        o.qj[l] = q[1];
        o.hx[l] = h[0];
        o.hy[l] = h[1];
        if S::R::ON {
            xi[l] = r;
        }
        o.fnm[l] = fn_mag;
        o.ratio[l] = out.ratio;
        o.sliding[l] = out.sliding;
        o.bad[l] = o.ratio[l] > limit || !(o.fx[l].is_finite() && o.fy[l].is_finite());
    }
}

#[cfg(test)]
mod tests {
    use super::super::normal::{Hertz, Linear};
    use super::super::rolling::Sds;
    use super::super::{
        Body, FrictionNoSpin, FrictionSpin, Frictionless, Lammps, SlotOf, StepCtx, Store1, Store2,
        pair,
    };
    use super::*;
    use crate::rng::Rng;

    /// The contact tests' law with viscous damping (used by the `V = true` kernels),
    /// the linear model's damping ratios and rolling resistance (read by the kernels
    /// that have them).
    fn law() -> LawParams {
        LawParams {
            gamma_n: 0.4,
            beta_n: 0.3,
            beta_s: 0.2,
            kr: 2e7,
            gamma_r: 5.0,
            mu_r: 0.05,
            ..super::super::tests::law()
        }
    }

    /// Random pairs of every kind: radii 1–5 mm, centre distances from coincident to
    /// well apart, speeds up to 2 m/s, spins up to 300 rad/s, histories up to 5e-6 m
    /// (steps of 1e-7 and 1e-5 s stick, 1e-3 s slides).
    fn random_lanes(rng: &mut Rng) -> PairIn {
        let mut p = PairIn::default();
        for l in 0..LANES {
            let ar = 1e-3 + 4e-3 * rng.uniform();
            let br = 1e-3 + 4e-3 * rng.uniform();
            let kind = rng.uniform();
            let dist = if kind < 0.05 {
                0.0
            } else {
                (ar + br) * (0.9 + 0.2 * rng.uniform())
            };
            let phi = std::f64::consts::TAU * rng.uniform();
            let x = [rng.uniform() - 0.5, rng.uniform() - 0.5];
            p.ax[l] = x[0];
            p.ay[l] = x[1];
            p.bx[l] = x[0] + dist * phi.cos();
            p.by[l] = x[1] + dist * phi.sin();
            p.avx[l] = 4.0 * rng.uniform() - 2.0;
            p.avy[l] = 4.0 * rng.uniform() - 2.0;
            p.bvx[l] = 4.0 * rng.uniform() - 2.0;
            p.bvy[l] = 4.0 * rng.uniform() - 2.0;
            p.aw[l] = 600.0 * rng.uniform() - 300.0;
            p.bw[l] = 600.0 * rng.uniform() - 300.0;
            p.ar[l] = ar;
            p.br[l] = br;
            p.aim[l] = 10.0 + 100.0 * rng.uniform();
            p.bim[l] = 10.0 + 100.0 * rng.uniform();
            p.hx[l] = 1e-5 * rng.uniform() - 5e-6;
            p.hy[l] = 1e-5 * rng.uniform() - 5e-6;
        }
        p
    }

    /// Rolling displacements of the lanes of `p`, up to 5e-6 m of either sign (from
    /// its histories, so every caller gives the same ones).
    fn rolling_in(p: &PairIn) -> [f64; LANES] {
        std::array::from_fn(|l| 0.7 * p.hx[l] - 0.3 * p.hy[l])
    }

    /// Compares every lane with `pair` bit for bit at a constant step; returns how
    /// many lanes touched and how many slid, so the caller can check that the cases
    /// were exercised.
    fn compare<S: Spec, const V: bool>(p: &PairIn, dt: f64) -> (usize, usize) {
        compare_after::<S, V>(p, dt, dt)
    }

    /// [`compare`] for a step `dt` after a step `dt_prev` (0: a run's first step); the
    /// lanes get the history step the engine gives them, `S::history_dt`.
    fn compare_after<S: Spec, const V: bool>(p: &PairIn, dt: f64, dt_prev: f64) -> (usize, usize) {
        let law = law();
        let ctx = StepCtx {
            dt,
            dt_prev,
            track: false,
        };
        // The engine's gather adds +0.0 to the first body's position, as `body` does
        // (it turns -0.0 into +0.0): both sides here get that input.
        let mut p = *p;
        for l in 0..LANES {
            p.ax[l] += 0.0;
            p.ay[l] += 0.0;
        }
        let p = &p;
        let mut o = PairOut::default();
        let xi_in = rolling_in(p);
        let mut xi = xi_in;
        pair_lanes::<S, V>(&law, S::history_dt(&ctx), 0.5, p, &mut xi, &mut o);
        let (mut touching, mut slid) = (0, 0);
        for l in 0..LANES {
            let a = Body {
                x: [p.ax[l] + 0.0, p.ay[l] + 0.0],
                v: [p.avx[l], p.avy[l]],
                w: p.aw[l],
                r: p.ar[l],
                inv_m: p.aim[l],
            };
            let b = Body {
                x: [p.bx[l], p.by[l]],
                v: [p.bvx[l], p.bvy[l]],
                w: p.bw[l],
                r: p.br[l],
                inv_m: p.bim[l],
            };
            let mut slot = SlotOf::<S>::default();
            slot.h.set([p.hx[l], p.hy[l]]);
            slot.r.set(xi_in[l]);
            let out = pair::<S, V>(&law, &ctx, &a, &b, &mut slot);
            // Bits, except that any NaN equals any NaN: neither IEEE nor Rust fixes
            // the sign or payload of a NaN a vector unit produces.
            let bits = |v: [f64; 2]| v.map(|x| if x.is_nan() { u64::MAX } else { x.to_bits() });
            assert_eq!(bits(slot.f), bits([o.fx[l], o.fy[l]]), "force, lane {l}");
            assert_eq!(
                bits(slot.q.get()),
                bits([o.qi[l], o.qj[l]]),
                "torque, lane {l}"
            );
            assert_eq!(
                bits(slot.h.get()),
                bits([o.hx[l], o.hy[l]]),
                "history, lane {l}"
            );
            assert_eq!(
                bits([slot.r.get(), 0.0]),
                bits([if S::R::ON { xi[l] } else { 0.0 }, 0.0]),
                "rolling displacement, lane {l}"
            );
            assert_eq!(
                bits([slot.fn_mag, out.ratio]),
                bits([o.fnm[l], o.ratio[l]]),
                "normal force and overlap ratio, lane {l}"
            );
            assert_eq!(out.sliding, o.sliding[l], "sliding, lane {l}");
            let bad = out.ratio > 0.5 || !slot.f.iter().all(|f| f.is_finite());
            assert_eq!(bad, o.bad[l], "bad, lane {l}");
            touching += (out.ratio > 0.0) as usize;
            slid += out.sliding as usize;
        }
        (touching, slid)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn lanes_avx2<S: Spec, const V: bool>(p: &PairIn, dt: f64, o: &mut PairOut) {
        pair_lanes::<S, V>(&law(), dt, 0.5, p, &mut rolling_in(p), o);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn lanes_avx512<S: Spec, const V: bool>(p: &PairIn, dt: f64, o: &mut PairOut) {
        pair_lanes::<S, V>(&law(), dt, 0.5, p, &mut rolling_in(p), o);
    }

    /// The kernel compiled for AVX2 and for AVX-512 (where this processor has them)
    /// gives the bits of the kernel compiled for the baseline instruction set.
    #[cfg(target_arch = "x86_64")]
    #[allow(unsafe_code)]
    fn compare_instruction_sets<S: Spec, const V: bool>(p: &PairIn, dt: f64) -> usize {
        let bits = |o: &PairOut| {
            let mut v = Vec::new();
            for a in [o.fx, o.fy, o.qi, o.qj, o.hx, o.hy, o.fnm, o.ratio] {
                v.extend(a.iter().map(|x| x.to_bits()));
            }
            v.extend(o.sliding.iter().chain(&o.bad).map(|&b| b as u64));
            v
        };
        let mut base = PairOut::default();
        pair_lanes::<S, V>(&law(), dt, 0.5, p, &mut rolling_in(p), &mut base);
        let mut checked = 0;
        if std::arch::is_x86_feature_detected!("avx2") {
            let mut o = PairOut::default();
            // SAFETY: the processor has AVX2, checked on the line above.
            unsafe { lanes_avx2::<S, V>(p, dt, &mut o) };
            assert_eq!(bits(&o), bits(&base), "AVX2");
            checked += 1;
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            let mut o = PairOut::default();
            // SAFETY: the processor has AVX-512F, checked on the line above.
            unsafe { lanes_avx512::<S, V>(p, dt, &mut o) };
            assert_eq!(bits(&o), bits(&base), "AVX-512");
            checked += 1;
        }
        checked
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn lanes_give_the_same_bits_for_every_instruction_set() {
        let mut rng = Rng::new(12);
        let mut checked = 0;
        for _ in 0..200 {
            let p = random_lanes(&mut rng);
            for dt in [1e-7, 1e-3] {
                checked += compare_instruction_sets::<FrictionSpin, false>(&p, dt);
                checked += compare_instruction_sets::<FrictionSpin, true>(&p, dt);
                checked += compare_instruction_sets::<Frictionless, false>(&p, dt);
                checked += compare_instruction_sets::<Lammps<FrictionSpin>, false>(&p, dt);
                checked += compare_instruction_sets::<FrictionSpin<Linear, Sds>, true>(&p, dt);
                checked += compare_instruction_sets::<FrictionSpin<Hertz, Sds>, false>(&p, dt);
            }
        }
        // Zero only on a processor with neither extension (nothing to compare).
        eprintln!("{checked} comparisons across instruction sets");
    }

    /// Lanes at the edges: signed zeros, pairs exactly touching, a NaN position, an
    /// infinite velocity, a huge history (sliding at once) and a zero history.
    #[test]
    fn lanes_equal_the_scalar_kernel_on_special_values() {
        let mut rng = Rng::new(13);
        let mut p = random_lanes(&mut rng);
        let r = 0.005;
        for l in 0..LANES {
            p.ar[l] = r;
            p.br[l] = r;
            p.ax[l] = -0.0;
            p.ay[l] = -0.0;
            p.bx[l] = 2.0 * r * (1.0 - 0.01 * l as f64);
            p.by[l] = -0.0;
        }
        p.bx[0] = 2.0 * r; // touching exactly: apart (d2 >= rsum^2)
        p.bx[1] = -0.0; // coincident, signed zeros
        p.ax[2] = f64::NAN;
        p.avx[3] = f64::INFINITY;
        p.hx[4] = 1.0;
        p.hy[4] = -1.0;
        p.hx[5] = 0.0;
        p.hy[5] = -0.0;
        p.aw[6] = -0.0;
        p.bw[6] = 0.0;
        for dt in [1e-7, 1e-3] {
            compare::<FrictionSpin, false>(&p, dt);
            compare::<FrictionSpin, true>(&p, dt);
            compare::<FrictionNoSpin, true>(&p, dt);
            compare::<Frictionless, false>(&p, dt);
            compare::<Frictionless, true>(&p, dt);
            compare_after::<Lammps<FrictionSpin>, false>(&p, dt, 0.0);
            compare_after::<Lammps<FrictionSpin>, true>(&p, dt, dt);
            compare_after::<Lammps<FrictionNoSpin>, false>(&p, dt, 0.5 * dt);
            compare::<FrictionSpin<Linear>, true>(&p, dt);
            compare::<FrictionSpin<Hertz, Sds>, true>(&p, dt);
            compare::<FrictionSpin<Linear, Sds>, false>(&p, dt);
        }
    }

    /// The LAMMPS convention (full radii as lever arms, the history integrated over
    /// the previous step) in lanes gives the scalar kernel's bits, at a run's first
    /// step (`dt_prev = 0`), at a constant step and after a change of step; the
    /// default kernels after a change of step too.
    #[test]
    fn lanes_equal_the_scalar_kernel_under_the_lammps_convention() {
        let mut rng = Rng::new(14);
        let mut totals = [0usize; 2];
        for _ in 0..300 {
            let p = random_lanes(&mut rng);
            for dt in [1e-7, 1e-5, 1e-3] {
                for dt_prev in [0.0, dt, 0.7 * dt] {
                    let (t, s) = compare_after::<Lammps<FrictionSpin>, false>(&p, dt, dt_prev);
                    compare_after::<Lammps<FrictionSpin>, true>(&p, dt, dt_prev);
                    compare_after::<Lammps<FrictionNoSpin>, false>(&p, dt, dt_prev);
                    compare_after::<Lammps<FrictionNoSpin>, true>(&p, dt, dt_prev);
                    compare_after::<FrictionSpin, false>(&p, dt, dt_prev);
                    totals[0] += t;
                    totals[1] += s;
                }
            }
        }
        assert!(totals.iter().all(|&c| c > 500), "{totals:?}");
    }

    #[test]
    fn lanes_equal_the_scalar_kernel_bit_for_bit() {
        let mut rng = Rng::new(11);
        let mut totals = [0usize; 3];
        for _ in 0..500 {
            let p = random_lanes(&mut rng);
            for dt in [1e-7, 1e-5, 1e-3] {
                let (t, s) = compare::<FrictionSpin, false>(&p, dt);
                compare::<FrictionSpin, true>(&p, dt);
                compare::<FrictionNoSpin, false>(&p, dt);
                compare::<FrictionNoSpin, true>(&p, dt);
                compare::<Frictionless, false>(&p, dt);
                compare::<Frictionless, true>(&p, dt);
                compare::<Frictionless<Linear>, true>(&p, dt);
                compare::<FrictionNoSpin<Linear>, true>(&p, dt);
                compare::<FrictionSpin<Linear>, false>(&p, dt);
                compare::<FrictionSpin<Linear>, true>(&p, dt);
                compare::<FrictionSpin<Hertz, Sds>, false>(&p, dt);
                compare::<FrictionSpin<Hertz, Sds>, true>(&p, dt);
                compare::<FrictionSpin<Linear, Sds>, true>(&p, dt);
                totals[0] += t;
                totals[1] += s;
                totals[2] += LANES - t;
            }
        }
        // Every case occurred many times: touching, sliding and apart lanes.
        assert!(totals.iter().all(|&c| c > 500), "{totals:?}");
    }
}
