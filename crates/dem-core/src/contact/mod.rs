//! The contact law of SPEC Eq. 2 and its alternatives, composed of sub-models in the
//! manner of LAMMPS GRANULAR's normal / damping / tangential / rolling models:
//!
//! - [`geometry`]: overlap, normal and `R*`, computed once per evaluation;
//! - [`normal`]: the normal model, Hertz in the `gran/hertz/history` form (the
//!   default, [`normal::Hertz`]) or the linear spring–dashpot ([`normal::Linear`]),
//!   each with its normal dashpot; it also gives the stiffness the time-step scan, the
//!   servo and the estimate before contact read;
//! - [`tangential`]: a history spring of stiffness `ks` times the normal model's scale,
//!   capped by Coulomb `mu |F_n|`, with the linear model's shear dashpot;
//! - [`rolling`]: none, or LAMMPS `rolling sds`;
//! - torque: `F_t` acts at the contact point, `r_i - delta/2` from each centre (the
//!   default convention; LAMMPS's takes the full radii, see [`Lammps`]).
//!
//! [`Spec`] selects at compile time what a scene keeps: a frictionless scene's slots
//! hold no history and no torque ([`Nothing`] is zero-sized), and the tangential code
//! is not compiled into its loop; a scene without rolling resistance carries no rolling
//! history. [`Lammps`] wraps a frictional choice in the convention of LAMMPS
//! `pair gran/hertz/history` (see [`crate::scene::ContactConvention`]). The one place
//! a scene's choice becomes a concrete law is `engine_for` in [`crate::sim`].
//!
//! One kernel, [`kernel`], serves the scalar path (energies tracked) and the 16-lane
//! path of [`lanes`] (which calls it per lane), so the two cannot drift.

pub(crate) mod geometry;
pub(crate) mod lanes;
pub(crate) mod normal;
#[cfg(test)]
mod properties;
pub(crate) mod rolling;
pub(crate) mod tangential;

use std::marker::PhantomData;

use geometry::PairGeometry;
use normal::{Hertz, NormalModel};
use rolling::{NoRolling, RollingModel};

/// Storage of two numbers that may be absent: `[f64; 2]` or the zero-sized [`Nothing`].
pub(crate) trait Store2: Copy + Default + Send + Sync + 'static {
    fn get(&self) -> [f64; 2];
    fn set(&mut self, v: [f64; 2]);
}

/// Storage of one number that may be absent: `f64` or [`Nothing`].
pub(crate) trait Store1: Copy + Default + Send + Sync + 'static {
    fn get(&self) -> f64;
    fn set(&mut self, v: f64);
}

/// Zero-sized stand-in for data a scene does not need.
#[derive(Clone, Copy, Default, Debug, PartialEq)]
pub(crate) struct Nothing;

impl Store2 for Nothing {
    #[inline(always)]
    fn get(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
    #[inline(always)]
    fn set(&mut self, _: [f64; 2]) {}
}

impl Store1 for Nothing {
    #[inline(always)]
    fn get(&self) -> f64 {
        0.0
    }
    #[inline(always)]
    fn set(&mut self, _: f64) {}
}

impl Store2 for [f64; 2] {
    #[inline(always)]
    fn get(&self) -> [f64; 2] {
        *self
    }
    #[inline(always)]
    fn set(&mut self, v: [f64; 2]) {
        *self = v;
    }
}

impl Store1 for f64 {
    #[inline(always)]
    fn get(&self) -> f64 {
        *self
    }
    #[inline(always)]
    fn set(&mut self, v: f64) {
        *self = v;
    }
}

/// The compile-time choice of contact physics.
pub(crate) trait Spec: Send + Sync + 'static {
    /// Tangential springs with Coulomb sliding.
    const FRICTION: bool;
    /// Spins enter the contact velocity and receive torques.
    const ROTATION: bool;
    /// Tangential history `DeltaS_t` of a pair.
    type H: Store2;
    /// Torques of a pair on its two particles.
    type Q: Store2;
    /// The normal model.
    type N: NormalModel;
    /// The rolling model.
    type R: RollingModel;
    /// The LAMMPS convention ([`Lammps`]): full radii as lever arms, history
    /// increments over the previous step.
    const LAMMPS: bool = false;

    /// The lever arms of the spin terms and torques of a contact with overlap
    /// `delta` between disks of radii `ri` and `rj` (for a wall, `rj` is ignored):
    /// the distances from the centres to the middle of the overlap, or the full radii
    /// under the LAMMPS convention.
    #[inline(always)]
    fn lever_arms(ri: f64, rj: f64, delta: f64) -> (f64, f64) {
        if Self::LAMMPS {
            (ri, rj)
        } else {
            (ri - 0.5 * delta, rj - 0.5 * delta)
        }
    }

    /// The time the tangential velocity at an evaluation is integrated over: this
    /// step, or under the LAMMPS convention the step that brought the positions here
    /// (the one the half-step velocity acted over; 0 at a run's first evaluation).
    #[inline(always)]
    fn history_dt(ctx: &StepCtx) -> f64 {
        if Self::LAMMPS { ctx.dt_prev } else { ctx.dt }
    }
}

/// The rolling displacement storage of a [`Spec`].
pub(crate) type RollOf<S> = <<S as Spec>::R as RollingModel>::S;

/// The pair slot of a [`Spec`].
pub(crate) type SlotOf<S> = Slot<<S as Spec>::H, <S as Spec>::Q, RollOf<S>>;

/// No friction: no history, no torque.
pub(crate) struct Frictionless<N = Hertz>(PhantomData<N>);
impl<N: NormalModel> Spec for Frictionless<N> {
    const FRICTION: bool = false;
    const ROTATION: bool = false;
    type H = Nothing;
    type Q = Nothing;
    type N = N;
    type R = NoRolling;
}

/// Friction on particles that do not rotate.
pub(crate) struct FrictionNoSpin<N = Hertz>(PhantomData<N>);
impl<N: NormalModel> Spec for FrictionNoSpin<N> {
    const FRICTION: bool = true;
    const ROTATION: bool = false;
    type H = [f64; 2];
    type Q = Nothing;
    type N = N;
    type R = NoRolling;
}

/// Friction with rotation, and rolling resistance when `R` has it: the general kernel.
pub(crate) struct FrictionSpin<N = Hertz, R = NoRolling>(PhantomData<(N, R)>);
impl<N: NormalModel, R: RollingModel> Spec for FrictionSpin<N, R> {
    const FRICTION: bool = true;
    const ROTATION: bool = true;
    type H = [f64; 2];
    type Q = [f64; 2];
    type N = N;
    type R = R;
}

/// A frictional choice `S` under the LAMMPS convention (frictionless contacts have no
/// convention to choose: their forces do not depend on it).
pub(crate) struct Lammps<S>(PhantomData<S>);
impl<S: Spec> Spec for Lammps<S> {
    const FRICTION: bool = S::FRICTION;
    const ROTATION: bool = S::ROTATION;
    type H = S::H;
    type Q = S::Q;
    type N = S::N;
    type R = S::R;
    const LAMMPS: bool = true;
}

/// Per-pair state and output: force on the first particle, torques on both, history.
#[derive(Clone, Copy, Default, Debug)]
pub(crate) struct Slot<H: Store2, Q: Store2, R: Store1 = Nothing> {
    /// Contact force on particle i (j gets the opposite), N.
    pub f: [f64; 2],
    /// Torques on i and j, N m.
    pub q: Q,
    /// Tangential displacement of i relative to j, m.
    pub h: H,
    /// Rolling displacement of i relative to j along the tangent, m.
    pub r: R,
    /// Normal force magnitude, N (0 when apart).
    pub fn_mag: f64,
}

/// What the engine keeps of a pair's [`Slot`] besides its histories (which it keeps
/// in arrays of their own, so that a list rebuild can free these outputs first and a
/// gather reads only them): what the integration sums. The kernel's normal force is
/// not kept (8 bytes per pair); users read the force's component along the current
/// normal instead ([`crate::Contact::normal_force`]).
#[derive(Clone, Copy, Default, Debug)]
pub(crate) struct PairForce<Q: Store2> {
    /// Contact force on particle i (j gets the opposite), N.
    pub f: [f64; 2],
    /// Torques on i and j, N m.
    pub q: Q,
}

impl<Q: Store2> PairForce<Q> {
    /// The outputs of a slot the kernel wrote.
    #[inline(always)]
    pub fn of<H: Store2, R: Store1>(slot: &Slot<H, Q, R>) -> Self {
        PairForce {
            f: slot.f,
            q: slot.q,
        }
    }
}

/// Per-wall-contact state and output.
#[derive(Clone, Copy, Default, Debug)]
pub(crate) struct WallSlot<H: Store2, R: Store1 = Nothing> {
    /// Force on the particle, N (the wall gets the opposite).
    pub f: [f64; 2],
    /// Torque on the particle, N m.
    pub t: f64,
    /// Tangential displacement of the particle relative to the wall, m.
    pub h: H,
    /// Rolling displacement of the particle relative to the wall, m.
    pub r: R,
    /// Normal force magnitude, N.
    pub fn_mag: f64,
}

/// The wall slot of a [`Spec`].
pub(crate) type WallSlotOf<S> = WallSlot<<S as Spec>::H, RollOf<S>>;

/// Coefficients the kernels read.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct LawParams {
    /// Normal coefficient: Pa for Hertz, N/m for the linear model.
    pub kn: f64,
    /// Tangential coefficient, in the units of `kn`.
    pub ks: f64,
    pub mu: f64,
    pub mu_wall: f64,
    /// Hertz's viscous normal damping, 1/(m s).
    pub gamma_n: f64,
    /// The linear model's normal and shear critical damping ratios.
    pub beta_n: f64,
    pub beta_s: f64,
    /// Rolling stiffness, N/m, damping, N s/m, and limit (rolling models only).
    pub kr: f64,
    pub gamma_r: f64,
    pub mu_r: f64,
}

/// What a kernel needs to know about the step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct StepCtx {
    /// This step, s.
    pub dt: f64,
    /// The previous step, s (positions one step back are `x - v dt_prev`).
    pub dt_prev: f64,
    /// Whether to compute the energy terms.
    pub track: bool,
}

/// Kinematics of one side of a contact.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Body {
    pub x: [f64; 2],
    pub v: [f64; 2],
    pub w: f64,
    pub r: f64,
    pub inv_m: f64,
}

/// What a kernel reports besides its slot.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct KernelOut {
    /// Overlap divided by the smaller radius (<= 0 when apart).
    pub ratio: f64,
    /// Elastic energy of the normal spring, J.
    pub elastic_n: f64,
    /// Elastic energy of the tangential spring, J.
    pub elastic_t: f64,
    /// Elastic energy of the rolling spring, J.
    pub elastic_r: f64,
    /// Energy dissipated by Coulomb sliding in this evaluation, J.
    pub slip: f64,
    /// Energy dissipated by the rolling resistance, slider and dashpot (and released
    /// by a rolling spring whose contact opened), in this evaluation, J.
    pub slip_r: f64,
    /// Energy dissipated by the normal and shear dashpots in this evaluation, J.
    pub viscous: f64,
    /// Energy the tangential spring gained without work in this evaluation, J: from its
    /// stiffness `ks sqrt(delta R*)` changing with the overlap (Eq. 2 has no potential
    /// for it) and from the projection onto the rotated tangent plane.
    pub coupling: f64,
    /// Whether the contact slides.
    pub sliding: bool,
}

#[inline(always)]
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// Disk–disk contact, energies tracked or not as `ctx.track` says (the tests' entry;
/// the engine calls [`kernel`] with the choice made at compile time). `b` is already
/// shifted to the periodic image that `a` meets. Writes the slot (zeroed when apart,
/// which also drops the histories).
#[cfg(test)]
#[inline(always)]
pub(crate) fn pair<S: Spec, const V: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    a: &Body,
    b: &Body,
    slot: &mut SlotOf<S>,
) -> KernelOut {
    if ctx.track {
        kernel::<S, V, true>(law, ctx, S::history_dt(ctx), a, b, slot)
    } else {
        kernel::<S, V, false>(law, ctx, S::history_dt(ctx), a, b, slot)
    }
}

/// The disk–disk kernel: every sub-model of `S` on one pair, `hdt` the time the
/// histories integrate over ([`Spec::history_dt`]). Without `TRACK` it has no branch
/// on the data: a pair that is apart is computed as if it touched and its outputs are
/// selected to zero at the end, so [`lanes`] can run it on 16 pairs in vector
/// instructions. With `TRACK` (energy bookkeeping, read from `ctx`) a pair that is
/// apart returns early with the energy its springs released; the forces are the same
/// bits either way (the energy terms only read them).
#[inline(always)]
pub(crate) fn kernel<S: Spec, const V: bool, const TRACK: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    hdt: f64,
    a: &Body,
    b: &Body,
    slot: &mut SlotOf<S>,
) -> KernelOut {
    let g = PairGeometry::new(a.x, a.r, b.x, b.r);
    kernel_at::<S, V, TRACK>(law, ctx, hdt, a, b, &g, slot)
}

/// [`kernel`] past the geometry: `g` is `PairGeometry::new` of the two bodies, which
/// [`lanes`] computes for all its lanes first (their square roots and divisions then
/// overlap instead of waiting on each other down one lane's chain).
#[inline(always)]
pub(crate) fn kernel_at<S: Spec, const V: bool, const TRACK: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    hdt: f64,
    a: &Body,
    b: &Body,
    g: &PairGeometry,
    slot: &mut SlotOf<S>,
) -> KernelOut {
    let g = *g;
    let mut out = KernelOut::default();
    if TRACK && g.apart {
        released_pair::<S>(law, ctx, a, b, &g, slot, &mut out);
        *slot = SlotOf::<S>::default();
        return out;
    }
    let n = g.n;
    let delta = g.delta;
    let sq = S::N::scale(delta, g.rstar);
    let mut fn_mag = law.kn * delta * sq;
    if TRACK {
        out.elastic_n = S::N::energy(fn_mag, delta);
    }
    let vr = [a.v[0] - b.v[0], a.v[1] - b.v[1]];
    let vn = vr[0] * n[0] + vr[1] * n[1];
    // The effective mass (only dashpots read it).
    let meff = if V { 1.0 / (a.inv_m + b.inv_m) } else { 0.0 };
    if V {
        // vn > 0 is closing (i moves towards j): damping adds repulsion.
        let c = S::N::pair_damping(law, sq, meff);
        fn_mag += c * vn;
        if TRACK {
            out.viscous = c * vn * vn * ctx.dt;
        }
    }
    let mut f = [-fn_mag * n[0], -fn_mag * n[1]];
    let (mut q, mut h, mut sliding) = ([0.0, 0.0], [0.0, 0.0], false);
    let mut xi = 0.0;
    if S::FRICTION {
        let kt_old = if TRACK {
            // Positions one step back are exactly x - v dt_prev in this scheme.
            let t = ctx.dt_prev;
            let ex = g.dx[0] - (b.v[0] - a.v[0]) * t;
            let ey = g.dx[1] - (b.v[1] - a.v[1]) * t;
            let delta_old = g.rsum - ex.hypot(ey);
            law.ks * S::N::scale(delta_old.max(0.0), g.rstar)
        } else {
            0.0
        };
        let (li, lj) = S::lever_arms(a.r, b.r, delta);
        let t = [-n[1], n[0]];
        let mut vt = [vr[0] - vn * n[0], vr[1] - vn * n[1]];
        if S::ROTATION {
            let ws = a.w * li + b.w * lj;
            vt = [vt[0] + ws * t[0], vt[1] + ws * t[1]];
        }
        let cap = law.mu * fn_mag.abs();
        let (mut ft, hn, s) = tangential::spring::<TRACK>(
            slot.h.get(),
            vt,
            hdt,
            n,
            law.ks * sq,
            kt_old,
            cap,
            &mut out,
        );
        if V && S::N::SHEAR_DASHPOT {
            let c = S::N::shear_damping(law, sq, meff);
            let fd = tangential::dashpot::<TRACK>(c, vt, ctx.dt, &mut out);
            ft = [ft[0] + fd[0], ft[1] + fd[1]];
        }
        (h, sliding) = (hn, s);
        f = [f[0] + ft[0], f[1] + ft[1]];
        if S::ROTATION {
            let c = cross(n, ft);
            q = [li * c, lj * c];
        }
        if S::R::ON {
            let vroll = g.rstar * (a.w - b.w);
            let cap_r = law.mu_r * fn_mag.abs();
            let (fr, x, _) =
                rolling::sds::<TRACK>(law, slot.r.get(), vroll, hdt, ctx.dt, cap_r, &mut out);
            xi = x;
            let m = g.rstar * fr;
            q = [q[0] + m, q[1] - m];
        }
    }
    let apart = g.apart;
    let keep = |v: f64| if apart { 0.0 } else { v };
    slot.f = [keep(f[0]), keep(f[1])];
    slot.q.set([keep(q[0]), keep(q[1])]);
    slot.h.set([keep(h[0]), keep(h[1])]);
    slot.r.set(keep(xi));
    slot.fn_mag = keep(fn_mag);
    out.ratio = keep(g.ratio);
    out.sliding = !apart && sliding;
    out
}

/// The energy a pair's springs held when it opened, released without work (their
/// stiffness dropped to zero at fixed displacement), into `out`.
#[inline(always)]
fn released_pair<S: Spec>(
    law: &LawParams,
    ctx: &StepCtx,
    a: &Body,
    b: &Body,
    g: &PairGeometry,
    slot: &SlotOf<S>,
    out: &mut KernelOut,
) {
    if !S::FRICTION {
        return;
    }
    let h = slot.h.get();
    if h != [0.0, 0.0] {
        let t = ctx.dt_prev;
        let ex = g.dx[0] - (b.v[0] - a.v[0]) * t;
        let ey = g.dx[1] - (b.v[1] - a.v[1]) * t;
        let delta_old = (g.rsum - ex.hypot(ey)).max(0.0);
        let kt_old = law.ks * S::N::scale(delta_old, g.rstar);
        let n = [g.dx[0] / g.d, g.dx[1] / g.d];
        let vr = [a.v[0] - b.v[0], a.v[1] - b.v[1]];
        let ws = if S::ROTATION {
            a.w * a.r + b.w * b.r
        } else {
            0.0
        };
        out.coupling = tangential::released(kt_old, h, vr, n, ws, ctx.dt);
    }
    if S::R::ON {
        // The rolling spring's last force still acts over this step's rolling.
        let xi = slot.r.get();
        let vroll = g.rstar * (a.w - b.w);
        out.slip_r = 0.5 * law.kr * (xi * xi + xi * vroll * ctx.dt);
    }
}

/// Disk–wall contact. The wall is the line through `p` with inward unit normal `nw`,
/// moving at `vw`; `R* = r`. Walls are few: this kernel is scalar, with branches,
/// and calls the same sub-models as [`kernel`]. With `TRACK` it adds the energy
/// terms (the forces are the same bits either way).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall<S: Spec, const V: bool, const TRACK: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    a: &Body,
    p: [f64; 2],
    nw: [f64; 2],
    vw: [f64; 2],
    slot: &mut WallSlotOf<S>,
) -> KernelOut {
    let delta = geometry::wall_overlap(a.x, a.r, p, nw);
    let mut out = KernelOut::default();
    // Overlap one step back (for the energy terms of the tangential spring).
    let delta_old = || {
        let t = ctx.dt_prev;
        let dist_old = (a.x[0] - a.v[0] * t - p[0] + vw[0] * t) * nw[0]
            + (a.x[1] - a.v[1] * t - p[1] + vw[1] * t) * nw[1];
        (a.r - dist_old).max(0.0)
    };
    if delta <= 0.0 {
        if S::FRICTION && TRACK {
            let h = slot.h.get();
            if h != [0.0, 0.0] {
                let kt_old = law.ks * S::N::scale(delta_old(), a.r);
                let vr = [a.v[0] - vw[0], a.v[1] - vw[1]];
                let ws = if S::ROTATION { a.w * a.r } else { 0.0 };
                out.coupling = tangential::released(kt_old, h, vr, [-nw[0], -nw[1]], ws, ctx.dt);
            }
            if S::R::ON {
                let xi = slot.r.get();
                out.slip_r = 0.5 * law.kr * (xi * xi + xi * a.r * a.w * ctx.dt);
            }
        }
        *slot = WallSlotOf::<S>::default();
        return out;
    }
    out.ratio = delta / a.r;
    // Normal from the particle to the wall.
    let n = [-nw[0], -nw[1]];
    let sq = S::N::scale(delta, a.r);
    let mut fn_mag = law.kn * delta * sq;
    out.elastic_n = S::N::energy(fn_mag, delta);
    let vr = [a.v[0] - vw[0], a.v[1] - vw[1]];
    let vn = vr[0] * n[0] + vr[1] * n[1];
    if V {
        let c = S::N::wall_damping(law, sq, a.inv_m);
        fn_mag += c * vn;
        out.viscous = c * vn * vn * ctx.dt;
    }
    let mut f = [-fn_mag * n[0], -fn_mag * n[1]];
    slot.t = 0.0;
    if S::FRICTION && law.mu_wall > 0.0 {
        let kt_old = if TRACK {
            law.ks * S::N::scale(delta_old(), a.r)
        } else {
            0.0
        };
        let (l, _) = S::lever_arms(a.r, a.r, delta);
        let t = [-n[1], n[0]];
        let mut vt = [vr[0] - vn * n[0], vr[1] - vn * n[1]];
        if S::ROTATION {
            let ws = a.w * l;
            vt = [vt[0] + ws * t[0], vt[1] + ws * t[1]];
        }
        let cap = law.mu_wall * fn_mag.abs();
        let h = slot.h.get();
        let (mut ft, hn, sliding) = tangential::spring::<TRACK>(
            h,
            vt,
            S::history_dt(ctx),
            n,
            law.ks * sq,
            kt_old,
            cap,
            &mut out,
        );
        out.sliding = sliding;
        if V && S::N::SHEAR_DASHPOT {
            let c = S::N::shear_damping(law, sq, 1.0 / a.inv_m);
            let fd = tangential::dashpot::<TRACK>(c, vt, ctx.dt, &mut out);
            ft = [ft[0] + fd[0], ft[1] + fd[1]];
        }
        slot.h.set(hn);
        f = [f[0] + ft[0], f[1] + ft[1]];
        if S::ROTATION {
            slot.t = l * cross(n, ft);
        }
        if S::R::ON {
            // Rolling resistance against a wall only where the wall has friction
            // (smooth platens resist neither sliding nor rolling). The wall does not
            // spin: the rolling velocity is the disk's, r w.
            let vroll = a.r * a.w;
            let cap_r = law.mu_r * fn_mag.abs();
            let xi = slot.r.get();
            let hdt = S::history_dt(ctx);
            let (fr, x, _) = rolling::sds::<TRACK>(law, xi, vroll, hdt, ctx.dt, cap_r, &mut out);
            slot.r.set(x);
            slot.t += a.r * fr;
        }
    }
    slot.f = f;
    slot.fn_mag = fn_mag;
    out
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The LAMMPS comparison scene's law, undamped, with no wall friction.
    pub(crate) fn law() -> LawParams {
        LawParams {
            kn: 5e9,
            ks: 5e8,
            mu: 0.3,
            mu_wall: 0.0,
            gamma_n: 0.0,
            ..LawParams::default()
        }
    }

    fn ctx(dt: f64) -> StepCtx {
        StepCtx {
            dt,
            dt_prev: dt,
            track: true,
        }
    }

    fn body(x: [f64; 2], r: f64) -> Body {
        Body {
            x,
            v: [0.0, 0.0],
            w: 0.0,
            r,
            inv_m: 1.0,
        }
    }

    #[test]
    fn normal_force_is_eq2() {
        let (r1, r2, delta) = (0.005, 0.003, 1e-4);
        let a = body([0.0, 0.0], r1);
        let b = body([r1 + r2 - delta, 0.0], r2);
        let mut slot = Slot::<Nothing, Nothing>::default();
        let out = pair::<Frictionless, false>(&law(), &ctx(1e-6), &a, &b, &mut slot);
        let rstar = r1 * r2 / (r1 + r2);
        let expected = 5e9 * delta * (delta * rstar).sqrt();
        // Only rounding separates the two expressions: 1e-12 relative.
        assert!(
            (slot.f[0] + expected).abs() < 1e-12 * expected,
            "{:?}",
            slot.f
        );
        assert_eq!(slot.f[1], 0.0);
        assert!((out.elastic_n - 0.4 * expected * delta).abs() < 1e-12 * expected * delta);
        assert!((out.ratio - delta / r2).abs() < 1e-9);
    }

    #[test]
    fn apart_pair_has_zero_force_and_drops_history() {
        let a = body([0.0, 0.0], 0.005);
        let b = body([0.0101, 0.0], 0.005);
        let mut slot = Slot::<[f64; 2], [f64; 2]> {
            h: [1e-5, 2e-5],
            ..Default::default()
        };
        pair::<FrictionSpin, false>(&law(), &ctx(1e-6), &a, &b, &mut slot);
        assert_eq!(slot.f, [0.0, 0.0]);
        assert_eq!(slot.h, [0.0, 0.0]);
    }

    #[test]
    fn coincident_centres_give_finite_forces() {
        let a = body([1.0, 1.0], 0.005);
        let b = body([1.0, 1.0], 0.005);
        let mut slot = Slot::<[f64; 2], [f64; 2]>::default();
        let out = pair::<FrictionSpin, true>(&law(), &ctx(1e-6), &a, &b, &mut slot);
        assert!(slot.f.iter().all(|f| f.is_finite()) && slot.f[0] < 0.0);
        assert!(slot.q.iter().all(|q| q.is_finite()));
        assert_eq!(out.ratio, 2.0);
    }

    #[test]
    fn tangential_force_caps_at_coulomb_and_torques_balance_lever_arms() {
        let (r, delta) = (0.005, 1e-4);
        let a = Body {
            v: [0.0, 1.0],
            ..body([0.0, 0.0], r)
        };
        let b = body([2.0 * r - delta, 0.0], r);
        let mut slot = Slot::<[f64; 2], [f64; 2]>::default();
        let dt = 1e-3; // large slip in one step: sliding
        let out = pair::<FrictionSpin, false>(&law(), &ctx(dt), &a, &b, &mut slot);
        let fnm = slot.fn_mag;
        assert!(out.sliding);
        let ft = slot.f[1];
        assert!((ft.abs() - 0.3 * fnm).abs() < 1e-12 * fnm);
        assert!(ft < 0.0, "friction opposes the motion of i");
        // Both torques come from the same force at the same contact point.
        let l = r - 0.5 * delta;
        assert!((slot.q[0] - l * ft).abs() < 1e-12 * fnm * r);
        assert_eq!(slot.q[0], slot.q[1]);
    }

    /// The LAMMPS convention: the spin term and the torques take the full radii, and
    /// the history integrates over the previous step (nothing at a run's first
    /// evaluation); the normal force is the default's to the bit.
    #[test]
    fn lammps_convention_uses_full_radii_and_the_previous_step() {
        let (r1, r2, delta) = (0.005, 0.003, 2e-4);
        let a = Body {
            v: [0.0, 0.1],
            w: 20.0,
            ..body([0.0, 0.0], r1)
        };
        let b = Body {
            w: -5.0,
            ..body([r1 + r2 - delta, 0.0], r2)
        };
        let dt = 1e-6;
        let first = StepCtx {
            dt,
            dt_prev: 0.0,
            track: false,
        };
        let mut slot = Slot::<[f64; 2], [f64; 2]>::default();
        pair::<Lammps<FrictionSpin>, false>(&law(), &first, &a, &b, &mut slot);
        assert_eq!(slot.h, [0.0, 0.0], "no increment at the first evaluation");
        assert_eq!(slot.q, [0.0, 0.0]);
        let mut default = Slot::<[f64; 2], [f64; 2]>::default();
        pair::<FrictionSpin, false>(&law(), &first, &a, &b, &mut default);
        assert_eq!(slot.fn_mag.to_bits(), default.fn_mag.to_bits());
        // Tangential velocity of a relative to b at the contact: v_y + w_a l_a + w_b l_b.
        let vt = |la: f64, lb: f64| 0.1 + 20.0 * la - 5.0 * lb;
        assert!((default.h[1] - vt(r1 - 0.5 * delta, r2 - 0.5 * delta) * dt).abs() < 1e-20);
        let later = StepCtx {
            dt: 2.0 * dt,
            dt_prev: dt,
            track: false,
        };
        let mut slot = Slot::<[f64; 2], [f64; 2]>::default();
        pair::<Lammps<FrictionSpin>, false>(&law(), &later, &a, &b, &mut slot);
        assert_eq!(slot.h[0], 0.0);
        assert!((slot.h[1] - vt(r1, r2) * dt).abs() < 1e-20, "{:?}", slot.h);
        let ft = slot.f[1];
        assert!((slot.q[0] - r1 * ft).abs() < 1e-15 * ft.abs() * r1);
        assert!((slot.q[1] - r2 * ft).abs() < 1e-15 * ft.abs() * r2);
    }
}
