//! The contact law of SPEC Eq. 2, composed of parts chosen by the scene.
//!
//! - normal: Hertz in the `gran/hertz/history` form `F_n = sqrt(delta R*) kn delta`,
//!   optionally with viscous damping `- sqrt(delta R*) m_eff gamma_n v_n`;
//! - tangential: a spring on the displacement `DeltaS_t` accumulated since the contact
//!   formed, `F_t = - sqrt(delta R*) ks DeltaS_t`, capped by Coulomb `mu |F_n|`;
//! - torque: `F_t` acts at the contact point, `r_i - delta/2` from each centre (the
//!   default convention; LAMMPS's takes the full radii, see [`Lammps`]).
//!
//! [`Spec`] selects at compile time what a scene keeps: a frictionless scene's slots
//! hold no history and no torque ([`Nothing`] is zero-sized), and the tangential code
//! is not compiled into its loop. [`Lammps`] wraps a frictional choice in the
//! convention of LAMMPS `pair gran/hertz/history` (see
//! [`crate::scene::ContactConvention`]): the full radii as the lever arms of the spin
//! terms and of the torques, and a history increment over the step that brought the
//! positions here (none at a run's first evaluation, as LAMMPS's setup).

pub(crate) mod lanes;
#[cfg(test)]
mod properties;

/// Storage of two numbers that may be absent: `[f64; 2]` or the zero-sized [`Nothing`].
pub(crate) trait Store2: Copy + Default + Send + Sync + 'static {
    fn get(&self) -> [f64; 2];
    fn set(&mut self, v: [f64; 2]);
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

/// No friction: no history, no torque.
pub(crate) struct Frictionless;
impl Spec for Frictionless {
    const FRICTION: bool = false;
    const ROTATION: bool = false;
    type H = Nothing;
    type Q = Nothing;
}

/// Friction on particles that do not rotate.
pub(crate) struct FrictionNoSpin;
impl Spec for FrictionNoSpin {
    const FRICTION: bool = true;
    const ROTATION: bool = false;
    type H = [f64; 2];
    type Q = Nothing;
}

/// Friction with rotation: the general kernel.
pub(crate) struct FrictionSpin;
impl Spec for FrictionSpin {
    const FRICTION: bool = true;
    const ROTATION: bool = true;
    type H = [f64; 2];
    type Q = [f64; 2];
}

/// A frictional choice `S` under the LAMMPS convention (frictionless contacts have no
/// convention to choose: their forces do not depend on it).
pub(crate) struct Lammps<S>(std::marker::PhantomData<S>);
impl<S: Spec> Spec for Lammps<S> {
    const FRICTION: bool = S::FRICTION;
    const ROTATION: bool = S::ROTATION;
    type H = S::H;
    type Q = S::Q;
    const LAMMPS: bool = true;
}

/// Per-pair state and output: force on the first particle, torques on both, history.
#[derive(Clone, Copy, Default, Debug)]
pub(crate) struct Slot<H: Store2, Q: Store2> {
    /// Contact force on particle i (j gets the opposite), N.
    pub f: [f64; 2],
    /// Torques on i and j, N m.
    pub q: Q,
    /// Tangential displacement of i relative to j, m.
    pub h: H,
    /// Normal force magnitude, N (0 when apart).
    pub fn_mag: f64,
}

/// What the engine keeps of a pair's [`Slot`] besides its history (which it keeps in
/// an array of its own, so that a list rebuild can free these outputs first and a
/// gather reads only them).
#[derive(Clone, Copy, Default, Debug)]
pub(crate) struct PairForce<Q: Store2> {
    /// Contact force on particle i (j gets the opposite), N.
    pub f: [f64; 2],
    /// Torques on i and j, N m.
    pub q: Q,
    /// Normal force magnitude, N (0 when apart).
    pub fn_mag: f64,
}

impl<Q: Store2> PairForce<Q> {
    /// The outputs of a slot the kernel wrote.
    #[inline(always)]
    pub fn of<H: Store2>(slot: &Slot<H, Q>) -> Self {
        PairForce {
            f: slot.f,
            q: slot.q,
            fn_mag: slot.fn_mag,
        }
    }
}

/// Per-wall-contact state and output.
#[derive(Clone, Copy, Default, Debug)]
pub(crate) struct WallSlot<H: Store2> {
    /// Force on the particle, N (the wall gets the opposite).
    pub f: [f64; 2],
    /// Torque on the particle, N m.
    pub t: f64,
    /// Tangential displacement of the particle relative to the wall, m.
    pub h: H,
    /// Normal force magnitude, N.
    pub fn_mag: f64,
}

/// Coefficients the kernels read.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LawParams {
    pub kn: f64,
    pub ks: f64,
    pub mu: f64,
    pub mu_wall: f64,
    pub gamma_n: f64,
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
    /// Energy dissipated by Coulomb sliding in this evaluation, J.
    pub slip: f64,
    /// Energy dissipated by viscous normal damping in this evaluation, J.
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

/// Tangential spring with Coulomb cap. `vt` is the tangential relative velocity of
/// the first body at the contact, integrated over `hdt`, `n` the normal,
/// `kt = ks sqrt(delta R*)` and `kt_old` the stiffness at the previous step (for the
/// energy terms only). Returns the tangential force on the first body and updates `h`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn tangential(
    h: &mut [f64; 2],
    vt: [f64; 2],
    hdt: f64,
    n: [f64; 2],
    ctx: &StepCtx,
    kt: f64,
    kt_old: f64,
    cap: f64,
    out: &mut KernelOut,
) -> [f64; 2] {
    // Accumulate, then remove the component along the current normal (SPEC, LAMMPS).
    let s1 = [h[0] + vt[0] * hdt, h[1] + vt[1] * hdt];
    let sn = s1[0] * n[0] + s1[1] * n[1];
    let mut s = [s1[0] - sn * n[0], s1[1] - sn * n[1]];
    let s2_sq = s[0] * s[0] + s[1] * s[1];
    if ctx.track {
        // Against the work v_in . (F_k dt + F_(k-1) dt) / 2 the scheme books, a spring
        // whose stiffness goes from kt_old to kt gains (kt - kt_old) S_new . S_old / 2
        // exactly; the projection removes kt_old |s1 - s2|^2 / 2 more.
        let s1_sq = s1[0] * s1[0] + s1[1] * s1[1];
        out.coupling =
            0.5 * kt_old * (s2_sq - s1_sq) + 0.5 * (kt - kt_old) * (s[0] * h[0] + s[1] * h[1]);
    }
    let mut ft = [-kt * s[0], -kt * s[1]];
    // Squares compared, so a sticking contact (most of them) takes no square root;
    // sqrt of the sum of squares, not hypot: forces are far from overflow, and libm
    // hypot was a quarter of the step time.
    let fs2 = ft[0] * ft[0] + ft[1] * ft[1];
    if fs2 > cap * cap {
        // Sliding: scale the spring back onto the Coulomb circle.
        let fs = fs2.sqrt();
        let scale = if fs > 0.0 { cap / fs } else { 0.0 };
        let s2 = s;
        s = [s[0] * scale, s[1] * scale];
        ft = [ft[0] * scale, ft[1] * scale];
        if ctx.track {
            // What the scheme's work identity leaves to the slider: with s3 = scale s2,
            // kt (1 - scale) s2 . (s3 + s_old) / 2 (for steady sliding, cap times the
            // slip length; zero when mu = 0, as no force did work).
            out.slip = 0.5 * kt * (1.0 - scale) * (s2[0] * (s[0] + h[0]) + s2[1] * (s[1] + h[1]));
        }
        out.sliding = true;
    }
    out.elastic_t = 0.5 * kt * (s[0] * s[0] + s[1] * s[1]);
    *h = s;
    ft
}

/// Energy released without work when a contact opens, against the scheme's work
/// identity: the spring held `kt_old |h|^2 / 2`, and its last force `-kt_old h` still
/// acts over this step's tangential slip `vt dt`. `vr` is the relative velocity of the
/// first body, `n` the normal, `ws` the spin term `w_i r_i + w_j r_j` (0 without
/// rotation).
#[inline]
fn released_spring(kt_old: f64, h: [f64; 2], vr: [f64; 2], n: [f64; 2], ws: f64, dt: f64) -> f64 {
    let vn = vr[0] * n[0] + vr[1] * n[1];
    let vt = [vr[0] - vn * n[0] - ws * n[1], vr[1] - vn * n[1] + ws * n[0]];
    -0.5 * kt_old * (h[0] * h[0] + h[1] * h[1] + (h[0] * vt[0] + h[1] * vt[1]) * dt)
}

/// Disk–disk contact. `b` is already shifted to the periodic image that `a` meets.
/// Writes the slot (zeroed when apart, which also drops the history).
#[inline(always)]
pub(crate) fn pair<S: Spec, const V: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    a: &Body,
    b: &Body,
    slot: &mut Slot<S::H, S::Q>,
) -> KernelOut {
    let dx = [b.x[0] - a.x[0], b.x[1] - a.x[1]];
    let d2 = dx[0] * dx[0] + dx[1] * dx[1];
    let rsum = a.r + b.r;
    let mut out = KernelOut::default();
    if d2 >= rsum * rsum {
        if S::FRICTION && ctx.track {
            // The contact opened: the spring energy it still held is released
            // without work (its stiffness dropped to zero at fixed DeltaS_t).
            let h = slot.h.get();
            if h != [0.0, 0.0] {
                let t = ctx.dt_prev;
                let ex = dx[0] - (b.v[0] - a.v[0]) * t;
                let ey = dx[1] - (b.v[1] - a.v[1]) * t;
                let delta_old = (rsum - ex.hypot(ey)).max(0.0);
                // `R*` rounded as the touching branch rounds it: `a.r * b.r` first, so
                // the result does not depend on which disk comes first.
                let rstar = a.r * b.r / rsum;
                let kt_old = law.ks * (delta_old * rstar).sqrt();
                let d = d2.sqrt();
                let n = [dx[0] / d, dx[1] / d];
                let vr = [a.v[0] - b.v[0], a.v[1] - b.v[1]];
                let ws = if S::ROTATION {
                    a.w * a.r + b.w * b.r
                } else {
                    0.0
                };
                out.coupling = released_spring(kt_old, h, vr, n, ws, ctx.dt);
            }
        }
        *slot = Slot::default();
        return out;
    }
    let d = d2.sqrt();
    out.ratio = (rsum - d) / a.r.min(b.r);
    // Coincident centres have no direction; +x is used so the result stays finite.
    let n = if d > 0.0 {
        let inv_d = 1.0 / d;
        [dx[0] * inv_d, dx[1] * inv_d]
    } else {
        [1.0, 0.0]
    };
    let delta = rsum - d;
    let rstar = a.r * b.r / rsum;
    let sq = (delta * rstar).sqrt();
    let mut fn_mag = law.kn * delta * sq;
    out.elastic_n = 0.4 * fn_mag * delta;
    let vr = [a.v[0] - b.v[0], a.v[1] - b.v[1]];
    let vn = vr[0] * n[0] + vr[1] * n[1];
    if V {
        // vn > 0 is closing (i moves towards j): damping adds repulsion.
        let meff = 1.0 / (a.inv_m + b.inv_m);
        let c = sq * meff * law.gamma_n;
        fn_mag += c * vn;
        out.viscous = c * vn * vn * ctx.dt;
    }
    let mut f = [-fn_mag * n[0], -fn_mag * n[1]];
    if S::FRICTION {
        let kt_old = if ctx.track {
            // Positions one step back are exactly x - v dt_prev in this scheme.
            let t = ctx.dt_prev;
            let ex = dx[0] - (b.v[0] - a.v[0]) * t;
            let ey = dx[1] - (b.v[1] - a.v[1]) * t;
            let delta_old = rsum - ex.hypot(ey);
            law.ks * (delta_old.max(0.0) * rstar).sqrt()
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
        let mut h = slot.h.get();
        let ft = tangential(
            &mut h,
            vt,
            S::history_dt(ctx),
            n,
            ctx,
            law.ks * sq,
            kt_old,
            law.mu * fn_mag.abs(),
            &mut out,
        );
        slot.h.set(h);
        f = [f[0] + ft[0], f[1] + ft[1]];
        if S::ROTATION {
            let s = cross(n, ft);
            slot.q.set([li * s, lj * s]);
        }
    }
    slot.f = f;
    slot.fn_mag = fn_mag;
    out
}

/// Disk–wall contact. The wall is the line through `p` with inward unit normal `nw`,
/// moving at `vw`; `R* = r`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(crate) fn wall<S: Spec, const V: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    a: &Body,
    p: [f64; 2],
    nw: [f64; 2],
    vw: [f64; 2],
    slot: &mut WallSlot<S::H>,
) -> KernelOut {
    let dist = (a.x[0] - p[0]) * nw[0] + (a.x[1] - p[1]) * nw[1];
    let delta = a.r - dist;
    let mut out = KernelOut::default();
    if delta <= 0.0 {
        if S::FRICTION && ctx.track {
            let h = slot.h.get();
            if h != [0.0, 0.0] {
                let t = ctx.dt_prev;
                let dist_old = (a.x[0] - a.v[0] * t - p[0] + vw[0] * t) * nw[0]
                    + (a.x[1] - a.v[1] * t - p[1] + vw[1] * t) * nw[1];
                let kt_old = law.ks * ((a.r - dist_old).max(0.0) * a.r).sqrt();
                let vr = [a.v[0] - vw[0], a.v[1] - vw[1]];
                let ws = if S::ROTATION { a.w * a.r } else { 0.0 };
                out.coupling = released_spring(kt_old, h, vr, [-nw[0], -nw[1]], ws, ctx.dt);
            }
        }
        *slot = WallSlot::default();
        return out;
    }
    out.ratio = delta / a.r;
    // Normal from the particle to the wall.
    let n = [-nw[0], -nw[1]];
    let sq = (delta * a.r).sqrt();
    let mut fn_mag = law.kn * delta * sq;
    out.elastic_n = 0.4 * fn_mag * delta;
    let vr = [a.v[0] - vw[0], a.v[1] - vw[1]];
    let vn = vr[0] * n[0] + vr[1] * n[1];
    if V {
        let c = sq * law.gamma_n / a.inv_m;
        fn_mag += c * vn;
        out.viscous = c * vn * vn * ctx.dt;
    }
    let mut f = [-fn_mag * n[0], -fn_mag * n[1]];
    slot.t = 0.0;
    if S::FRICTION && law.mu_wall > 0.0 {
        let kt_old = if ctx.track {
            let t = ctx.dt_prev;
            let dist_old = (a.x[0] - a.v[0] * t - p[0] + vw[0] * t) * nw[0]
                + (a.x[1] - a.v[1] * t - p[1] + vw[1] * t) * nw[1];
            law.ks * ((a.r - dist_old).max(0.0) * a.r).sqrt()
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
        let mut h = slot.h.get();
        let ft = tangential(
            &mut h,
            vt,
            S::history_dt(ctx),
            n,
            ctx,
            law.ks * sq,
            kt_old,
            law.mu_wall * fn_mag.abs(),
            &mut out,
        );
        slot.h.set(h);
        f = [f[0] + ft[0], f[1] + ft[1]];
        if S::ROTATION {
            slot.t = l * cross(n, ft);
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
