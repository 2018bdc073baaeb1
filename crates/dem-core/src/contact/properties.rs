//! Laws of the disk–disk kernel that hold for every input, checked with proptest on
//! generated pairs: the force is antisymmetric (swapping the two disks negates it and
//! swaps the torques), zero when apart, bounded at touching (continuous where the
//! model's dashpots vanish with the overlap), and the 16-lane kernel gives the scalar
//! kernel's bits on arbitrary lanes, in every instruction set the engine may compile
//! it for; each for every kernel the engine has: Hertz and the linear spring–dashpot,
//! frictionless, frictional with and without spins, with and without rolling
//! resistance, the LAMMPS convention, viscous or not (the twenty of `engine_for`).
//!
//! The pairs span radii from 0.1 mm to 10 cm, centres up to 100 m from the origin,
//! overlaps from 1e-15 of the radii sum to half of it, separations from touching to
//! ten radii sums, speeds up to 10 m/s, spins up to 1000 rad/s, tangential and rolling
//! histories up to 1 mm and steps from 1e-9 to 1e-3 s (which stick and slide); the
//! lane comparison adds lanes of arbitrary `f64` bits (NaN, infinities, subnormals). Runs are deterministic:
//! a fixed seed (`PROPTEST_RNG_SEED` overrides it, `PROPTEST_CASES` the case counts),
//! and no failure files are written.

use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed, TestRunner};

use super::lanes::{LANES, PairIn, PairOut, pair_lanes};
use super::normal::{Hertz, Linear, NormalModel};
use super::rolling::{RollingModel, Sds};
use super::{
    Body, FrictionNoSpin, FrictionSpin, Frictionless, KernelOut, Lammps, LawParams, SlotOf, Spec,
    StepCtx, Store1, Store2, pair,
};

/// Seed of every run unless `PROPTEST_RNG_SEED` is set [choice: "granhet" in ASCII].
const SEED: u64 = 0x0067_7261_6e68_6574;

/// A deterministic configuration of `cases` cases, without failure persistence.
fn config(cases: u32) -> Config {
    let env = Config::default();
    Config {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            env.cases
        } else {
            cases
        },
        rng_seed: match env.rng_seed {
            RngSeed::Random => RngSeed::Fixed(SEED),
            fixed => fixed,
        },
        failure_persistence: None,
        ..env
    }
}

/// Runs `test` on `cases` values of `strategy` (or `PROPTEST_CASES`); panics with the
/// shrunk input on failure. Returns the number of cases run.
fn check<S: Strategy>(
    cases: u32,
    strategy: S,
    test: impl Fn(S::Value) -> Result<(), TestCaseError>,
) -> usize
where
    S::Value: std::fmt::Debug,
{
    let config = config(cases);
    let n = config.cases as usize;
    let mut runner = TestRunner::new(config);
    if let Err(e) = runner.run(&strategy, test) {
        panic!("{e}");
    }
    n
}

/// `10^e` for `e` uniform in `[lo, hi)`: magnitudes spread over decades.
fn decades(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..hi).prop_map(|e| 10f64.powf(e))
}

/// A signed magnitude of `decades(lo, hi)`, or zero one time in eight.
fn signed(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    prop_oneof![
        7 => (decades(lo, hi), any::<bool>()).prop_map(|(m, neg)| if neg { -m } else { m }),
        1 => Just(0.0),
    ]
}

/// A contact law: kn 1e6 to 1e11 (Pa for Hertz, N/m for the linear model), ks up to
/// kn, friction up to 1, Hertz's viscous damping up to 100, the linear model's damping
/// ratios up to 1, rolling stiffness 1e2 to 1e9 N/m (positive, as a scene must give
/// it), rolling damping up to 100 N s/m and rolling friction up to 0.5; each but the
/// two stiffnesses zero at times. Every kernel reads only its own coefficients.
fn law() -> impl Strategy<Value = LawParams> {
    let ratio = || prop_oneof![Just(0.0), 0.0..1.0f64];
    (
        (
            decades(6.0, 11.0),
            ratio(),
            ratio(),
            prop_oneof![Just(0.0), decades(-3.0, 2.0)],
        ),
        (
            ratio(),
            ratio(),
            decades(2.0, 9.0),
            prop_oneof![Just(0.0), decades(-3.0, 2.0)],
            prop_oneof![Just(0.0), 0.0..0.5f64],
        ),
    )
        .prop_map(
            |((kn, ks_ratio, mu, gamma_n), (beta_n, beta_s, kr, gamma_r, mu_r))| LawParams {
                kn,
                ks: ks_ratio * kn,
                mu,
                mu_wall: mu,
                gamma_n,
                beta_n,
                beta_s,
                kr,
                gamma_r,
                mu_r,
            },
        )
}

/// How far apart a generated pair's centres are.
#[derive(Debug, Clone, Copy)]
enum Gap {
    /// Overlap `delta = rsum * 10^e`, e in [-15, -0.3): from round-off to half the sum.
    Overlap(f64),
    /// Separation `rsum * 10^e` beyond touching, e in [-15, 1).
    Apart(f64),
    /// Centre distance `rsum * u`, u in [0.5, 1.5).
    Near(f64),
    /// Centres coincide.
    Coincident,
}

/// Two disks and the tangential and rolling histories of the first relative to the
/// second.
#[derive(Debug, Clone, Copy)]
struct Pair {
    a: Body,
    b: Body,
    h: [f64; 2],
    xi: f64,
}

fn gap() -> impl Strategy<Value = Gap> {
    prop_oneof![
        4 => (-15.0..-0.3f64).prop_map(Gap::Overlap),
        3 => (-15.0..1.0f64).prop_map(Gap::Apart),
        3 => (0.5..1.5f64).prop_map(Gap::Near),
        1 => Just(Gap::Coincident),
    ]
}

fn body(x: [f64; 2], r: f64, v: [f64; 2], w: f64, inv_m: f64) -> Body {
    Body { x, v, w, r, inv_m }
}

/// Pairs of every kind; `coincident` allows centres on each other.
fn pairs(coincident: bool) -> impl Strategy<Value = Pair> {
    let side = || {
        (
            decades(-4.0, -1.0),
            [signed(-6.0, 1.0), signed(-6.0, 1.0)],
            signed(-3.0, 3.0),
            decades(-3.0, 6.0),
        )
    };
    (
        side(),
        side(),
        [signed(-3.0, 2.0), signed(-3.0, 2.0)],
        gap(),
        0.0..std::f64::consts::TAU,
        [signed(-12.0, -3.0), signed(-12.0, -3.0)],
        signed(-12.0, -3.0),
    )
        .prop_filter("coincident centres", move |t| {
            coincident || !matches!(t.3, Gap::Coincident)
        })
        .prop_map(
            |((ra, va, wa, ima), (rb, vb, wb, imb), xa, gap, phi, h, xi)| {
                let rsum = ra + rb;
                let d = match gap {
                    Gap::Overlap(e) => rsum - rsum * 10f64.powf(e),
                    Gap::Apart(e) => rsum + rsum * 10f64.powf(e),
                    Gap::Near(u) => rsum * u,
                    Gap::Coincident => 0.0,
                };
                let xb = [xa[0] + d * phi.cos(), xa[1] + d * phi.sin()];
                Pair {
                    a: body(xa, ra, va, wa, ima),
                    b: body(xb, rb, vb, wb, imb),
                    h,
                    xi,
                }
            },
        )
}

/// Step contexts: dt from 1e-9 to 1e-3 s, energy tracking on or off.
fn ctx() -> impl Strategy<Value = StepCtx> {
    (decades(-9.0, -3.0), 0.5..2.0f64, any::<bool>()).prop_map(|(dt, prev, track)| StepCtx {
        dt,
        dt_prev: dt * prev,
        track,
    })
}

/// The kernel on `p` and on the swapped pair (histories negated, as the second disk
/// sees them), returning both slots and reports.
type Both<S> = (SlotOf<S>, KernelOut, SlotOf<S>, KernelOut);

fn both_ways<S: Spec, const V: bool>(law: &LawParams, ctx: &StepCtx, p: &Pair) -> Both<S> {
    let mut ab = SlotOf::<S>::default();
    ab.h.set(p.h);
    ab.r.set(p.xi);
    let out_ab = pair::<S, V>(law, ctx, &p.a, &p.b, &mut ab);
    let mut ba = SlotOf::<S>::default();
    ba.h.set([-p.h[0], -p.h[1]]);
    ba.r.set(-p.xi);
    let out_ba = pair::<S, V>(law, ctx, &p.b, &p.a, &mut ba);
    (ab, out_ab, ba, out_ba)
}

/// Swapping the disks negates the force and the new histories (tangential and
/// rolling), swaps the two torques and leaves the normal force, overlap ratio, sliding
/// flag and every energy term as they were. Exact: each operation of the kernel is
/// either symmetric in the two disks (`+`, `*`, `min` of their values) or odd in the
/// branch vector or the spin difference (`x - y = -(y - x)` in IEEE arithmetic), so no
/// rounding differs. Equality is `==` (a zero may change sign).
fn antisymmetric<S: Spec, const V: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    p: &Pair,
) -> Result<(), TestCaseError> {
    let (ab, out_ab, ba, out_ba) = both_ways::<S, V>(law, ctx, p);
    prop_assert!(
        ab.f[0] == -ba.f[0] && ab.f[1] == -ba.f[1],
        "force {:?} against {:?}",
        ab.f,
        ba.f
    );
    prop_assert_eq!(ab.fn_mag, ba.fn_mag);
    let (hab, hba) = (ab.h.get(), ba.h.get());
    prop_assert!(
        hab[0] == -hba[0] && hab[1] == -hba[1],
        "history {:?} against {:?}",
        hab,
        hba
    );
    prop_assert!(
        ab.r.get() == -ba.r.get(),
        "rolling {} against {}",
        ab.r.get(),
        ba.r.get()
    );
    let (qab, qba) = (ab.q.get(), ba.q.get());
    prop_assert!(
        qab[0] == qba[1] && qab[1] == qba[0],
        "torques {:?} against {:?}",
        qab,
        qba
    );
    let report = |o: &KernelOut| {
        (
            o.ratio,
            o.elastic_n,
            o.elastic_t,
            o.slip,
            o.viscous,
            o.coupling,
            o.sliding,
            o.elastic_r,
            o.slip_r,
        )
    };
    prop_assert_eq!(report(&out_ab), report(&out_ba));
    Ok(())
}

/// Runs `$f::<S, V>(args)?` for every kernel `engine_for` builds: ten contact kinds
/// (Hertz and linear, frictionless, frictional without and with spins, with rolling
/// resistance, and the LAMMPS convention of Hertz), each without and with dashpots.
macro_rules! every_kernel {
    ($f:ident, $($arg:expr),*) => {{
        every_kernel!(@both $f, FrictionSpin, $($arg),*);
        every_kernel!(@both $f, FrictionNoSpin, $($arg),*);
        every_kernel!(@both $f, Frictionless, $($arg),*);
        every_kernel!(@both $f, FrictionSpin<Hertz, Sds>, $($arg),*);
        every_kernel!(@both $f, Lammps<FrictionSpin>, $($arg),*);
        every_kernel!(@both $f, Lammps<FrictionNoSpin>, $($arg),*);
        every_kernel!(@both $f, FrictionSpin<Linear>, $($arg),*);
        every_kernel!(@both $f, FrictionNoSpin<Linear>, $($arg),*);
        every_kernel!(@both $f, Frictionless<Linear>, $($arg),*);
        every_kernel!(@both $f, FrictionSpin<Linear, Sds>, $($arg),*);
    }};
    (@both $f:ident, $s:ty, $($arg:expr),*) => {{
        $f::<$s, false>($($arg),*)?;
        $f::<$s, true>($($arg),*)?;
    }};
}

/// 8,192 cases of twenty kernels each, about 0.2 s.
#[test]
fn force_is_antisymmetric() {
    // Coincident centres are left out: their normal is +x by convention for both
    // orders, so the pair pushes both disks the same way (tested apart below).
    check(8192, (law(), ctx(), pairs(false)), |(law, ctx, p)| {
        every_kernel!(antisymmetric, &law, &ctx, &p);
        Ok(())
    });
}

/// 1,024 cases: coincident centres give finite forces along -x for both orders.
#[test]
fn coincident_centres_push_along_the_conventional_normal() {
    check(1024, (law(), ctx(), pairs(true)), |(law, ctx, mut p)| {
        p.b.x = p.a.x;
        let (ab, _, ba, _) = both_ways::<FrictionSpin, true>(&law, &ctx, &p);
        prop_assert!(ab.f.iter().chain(&ba.f).all(|f| f.is_finite()));
        // Overlap rsum, no viscous term without relative normal speed: -x both ways.
        let still = Pair {
            a: Body { v: [0.0; 2], ..p.a },
            b: Body { v: [0.0; 2], ..p.b },
            ..p
        };
        let (ab, _, ba, _) = both_ways::<Frictionless, true>(&law, &ctx, &still);
        prop_assert!(ab.f[0] < 0.0 && ba.f[0] < 0.0 && ab.f[1] == 0.0);
        Ok(())
    });
}

/// Apart (`|d|^2 >= (r_a + r_b)^2`, evaluated as the kernel does): force, torques,
/// normal force and histories all zero, whatever the velocities, spins and histories.
fn zero_when_apart<S: Spec, const V: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    p: &Pair,
) -> Result<(), TestCaseError> {
    let dx = [p.b.x[0] - p.a.x[0], p.b.x[1] - p.a.x[1]];
    let rsum = p.a.r + p.b.r;
    if dx[0] * dx[0] + dx[1] * dx[1] < rsum * rsum {
        return Ok(());
    }
    let (ab, out, _, _) = both_ways::<S, V>(law, ctx, p);
    prop_assert!(ab.f == [0.0; 2] && ab.fn_mag == 0.0, "force {:?}", ab.f);
    prop_assert!(ab.q.get() == [0.0; 2] && ab.h.get() == [0.0; 2] && ab.r.get() == 0.0);
    prop_assert!(out.ratio == 0.0 && !out.sliding);
    prop_assert!(out.elastic_n == 0.0 && out.elastic_t == 0.0 && out.viscous == 0.0);
    prop_assert!(out.elastic_r == 0.0);
    Ok(())
}

/// 8,192 cases of twenty kernels each, about 0.2 s.
#[test]
fn force_is_zero_when_apart() {
    let apart = pairs(false).prop_filter("touching", |p| {
        let d = [p.b.x[0] - p.a.x[0], p.b.x[1] - p.a.x[1]];
        let rsum = p.a.r + p.b.r;
        d[0] * d[0] + d[1] * d[1] >= rsum * rsum
    });
    check(8192, (law(), ctx(), apart), |(law, ctx, p)| {
        every_kernel!(zero_when_apart, &law, &ctx, &p);
        Ok(())
    });
}

/// Touching with overlap `delta` (the kernel's own `rsum - |d|`), normal scale
/// `s(delta)` of the model (`sqrt(delta R*)` for Hertz, 1 for the linear model), normal
/// and shear dashpot coefficients `c_n`, `c_s` and relative speed `v` (`|v_t| <= v +
/// |w_a l_a + w_b l_b|` with spins): the normal force is at most `F_n = kn delta s + c_n
/// v`, the tangential at most `F_t = mu F_n + c_s |v_t|`, the force at most
/// `sqrt(F_n^2 + F_t^2)`, and each torque at most its lever arm (`|r - delta / 2|`, or
/// `r` under the LAMMPS convention) times `F_t`, plus `R* mu_r F_n` with rolling
/// resistance. For Hertz every term tends to zero with `delta` (its dashpots scale
/// with `s`), and an apart pair has zero force (above), so the force is continuous at
/// touching, with modulus `O(sqrt(delta))`; so is the linear model's without
/// dashpots. The linear dashpots do not vanish with the overlap: the force jumps at
/// touching by at most `c_n v` and `c_s |v_t|`, as PFC's linear model does. The bounds
/// hold to rounding of the few products that form the force: 1e-12 relative is some
/// 5,000 ulps of margin.
fn bounded_at_touching<S: Spec, const V: bool>(
    law: &LawParams,
    ctx: &StepCtx,
    p: &Pair,
) -> Result<(), TestCaseError> {
    let dx = [p.b.x[0] - p.a.x[0], p.b.x[1] - p.a.x[1]];
    let rsum = p.a.r + p.b.r;
    let d2 = dx[0] * dx[0] + dx[1] * dx[1];
    if d2 >= rsum * rsum {
        return Ok(());
    }
    let delta = rsum - d2.sqrt();
    let rstar = p.a.r * p.b.r / rsum;
    let meff = 1.0 / (p.a.inv_m + p.b.inv_m);
    let sq = S::N::scale(delta, rstar);
    let vr = (p.a.v[0] - p.b.v[0]).hypot(p.a.v[1] - p.b.v[1]);
    // Lever arms of the spin terms and torques, as the kernel's convention forms them.
    let (li, lj) = S::lever_arms(p.a.r, p.b.r, delta);
    let spin = if S::ROTATION {
        (p.a.w * li + p.b.w * lj).abs()
    } else {
        0.0
    };
    let cn = if V {
        S::N::pair_damping(law, sq, meff)
    } else {
        0.0
    };
    let cs = if V && S::N::SHEAR_DASHPOT {
        S::N::shear_damping(law, sq, meff)
    } else {
        0.0
    };
    let (mu, mu_r) = match (S::FRICTION, S::R::ON) {
        (false, _) => (0.0, 0.0),
        (true, rolling) => (law.mu, if rolling { law.mu_r } else { 0.0 }),
    };
    let margin = 1.0 + 1e-12;
    let fn_bound = law.kn * delta * sq + cn * vr;
    let ft_bound = if S::FRICTION {
        mu * fn_bound + cs * (vr + spin)
    } else {
        0.0
    };
    let bound = fn_bound.hypot(ft_bound) * margin;
    let (ab, _, _, _) = both_ways::<S, V>(law, ctx, p);
    let f = ab.f[0].hypot(ab.f[1]);
    prop_assert!(f <= bound, "|F| {f} above {bound} at overlap {delta}");
    let roll = rstar * mu_r * fn_bound;
    let (qi, qj) = (
        (li.abs() * ft_bound + roll) * margin,
        (lj.abs() * ft_bound + roll) * margin,
    );
    let q = ab.q.get();
    prop_assert!(
        q[0].abs() <= qi && q[1].abs() <= qj,
        "torques {q:?} above {qi} and {qj}"
    );
    Ok(())
}

/// 8,192 cases of twenty kernels each, about 0.2 s.
#[test]
fn force_is_bounded_and_continuous_at_touching() {
    // Overlaps down to 1e-15 of the radii sum: the last bits of a touching pair.
    let touching = (pairs(false), -15.0..-0.3f64).prop_map(|(mut p, e)| {
        let d = [p.b.x[0] - p.a.x[0], p.b.x[1] - p.a.x[1]];
        let len = d[0].hypot(d[1]);
        let rsum = p.a.r + p.b.r;
        let want = rsum * (1.0 - 10f64.powf(e));
        p.b.x = [p.a.x[0] + d[0] / len * want, p.a.x[1] + d[1] / len * want];
        p
    });
    check(8192, (law(), ctx(), touching), |(law, ctx, p)| {
        every_kernel!(bounded_at_touching, &law, &ctx, &p);
        Ok(())
    });
}

/// Lanes of generated pairs, or, one lane in eight, of arbitrary `f64` bits, with the
/// lanes' rolling displacements.
fn lanes() -> impl Strategy<Value = (PairIn, [f64; LANES])> {
    let lane = prop_oneof![
        7 => pairs(true).prop_map(|p| {
            ([
                p.a.x[0], p.a.x[1], p.a.v[0], p.a.v[1], p.a.w, p.a.r, p.a.inv_m, p.b.x[0],
                p.b.x[1], p.b.v[0], p.b.v[1], p.b.w, p.b.r, p.b.inv_m, p.h[0], p.h[1],
            ], p.xi)
        }),
        1 => (proptest::array::uniform16(any::<f64>()), any::<f64>()),
    ];
    proptest::collection::vec(lane, LANES).prop_map(|ls| {
        let mut p = PairIn::default();
        let mut xi = [0.0; LANES];
        for (l, (v, x)) in ls.iter().enumerate() {
            xi[l] = *x;
            // The engine gathers the first body's position as `x + 0.0` (which turns
            // -0.0 into +0.0) for both kernels; so do the inputs here.
            p.ax[l] = v[0] + 0.0;
            p.ay[l] = v[1] + 0.0;
            p.avx[l] = v[2];
            p.avy[l] = v[3];
            p.aw[l] = v[4];
            p.ar[l] = v[5];
            p.aim[l] = v[6];
            p.bx[l] = v[7];
            p.by[l] = v[8];
            p.bvx[l] = v[9];
            p.bvy[l] = v[10];
            p.bw[l] = v[11];
            p.br[l] = v[12];
            p.bim[l] = v[13];
            p.hx[l] = v[14];
            p.hy[l] = v[15];
        }
        (p, xi)
    })
}

/// Bits, any NaN counting as any NaN: neither IEEE nor Rust fixes the sign or payload of
/// a NaN a vector unit produces.
fn bits(x: f64) -> u64 {
    if x.is_nan() { u64::MAX } else { x.to_bits() }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn lanes_avx2<S: Spec, const V: bool>(
    law: &LawParams,
    dt: f64,
    limit: f64,
    p: &PairIn,
    xi: &mut [f64; LANES],
    o: &mut PairOut,
) {
    pair_lanes::<S, V>(law, dt, limit, p, xi, o);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn lanes_avx512<S: Spec, const V: bool>(
    law: &LawParams,
    dt: f64,
    limit: f64,
    p: &PairIn,
    xi: &mut [f64; LANES],
    o: &mut PairOut,
) {
    pair_lanes::<S, V>(law, dt, limit, p, xi, o);
}

/// One build's outputs and new rolling displacements.
type LaneRun = (&'static str, PairOut, [f64; LANES]);

/// The lane kernel built for each instruction set this processor has, as the engine
/// dispatches it: the baseline, AVX2 and AVX-512, each from rolling displacements
/// `xi`.
#[allow(unsafe_code)]
fn lane_builds<S: Spec, const V: bool>(
    law: &LawParams,
    dt: f64,
    limit: f64,
    p: &PairIn,
    xi: &[f64; LANES],
) -> Vec<LaneRun> {
    let mut v = Vec::new();
    let (mut o, mut x) = (PairOut::default(), *xi);
    pair_lanes::<S, V>(law, dt, limit, p, &mut x, &mut o);
    v.push(("baseline", o, x));
    #[cfg(target_arch = "x86_64")]
    {
        if std::arch::is_x86_feature_detected!("avx2") {
            let (mut o, mut x) = (PairOut::default(), *xi);
            // SAFETY: the processor has AVX2, checked on the line above.
            unsafe { lanes_avx2::<S, V>(law, dt, limit, p, &mut x, &mut o) };
            v.push(("AVX2", o, x));
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            let (mut o, mut x) = (PairOut::default(), *xi);
            // SAFETY: the processor has AVX-512F, checked on the line above.
            unsafe { lanes_avx512::<S, V>(law, dt, limit, p, &mut x, &mut o) };
            v.push(("AVX-512", o, x));
        }
    }
    v
}

/// Every lane of every build equals the scalar kernel without energy terms, bit for
/// bit: force, torques, histories (the rolling one where the kernel has it), normal
/// force, overlap ratio, sliding and the overlap-or-non-finite flag. Returns how many
/// lanes touched and slid.
fn lanes_equal_scalar<S: Spec, const V: bool>(
    law: &LawParams,
    (dt, dt_prev): (f64, f64),
    limit: f64,
    p: &PairIn,
    xi: &[f64; LANES],
) -> Result<[usize; 2], TestCaseError> {
    let ctx = StepCtx {
        dt,
        dt_prev,
        track: false,
    };
    // The lanes get the history step the engine gives them.
    let hdt = S::history_dt(&ctx);
    let builds = lane_builds::<S, V>(law, hdt, limit, p, xi);
    let mut seen = [0; 2];
    for l in 0..LANES {
        let a = body(
            [p.ax[l], p.ay[l]],
            p.ar[l],
            [p.avx[l], p.avy[l]],
            p.aw[l],
            p.aim[l],
        );
        let b = body(
            [p.bx[l], p.by[l]],
            p.br[l],
            [p.bvx[l], p.bvy[l]],
            p.bw[l],
            p.bim[l],
        );
        let mut slot = SlotOf::<S>::default();
        slot.h.set([p.hx[l], p.hy[l]]);
        slot.r.set(xi[l]);
        let out = pair::<S, V>(law, &ctx, &a, &b, &mut slot);
        let (q, h) = (slot.q.get(), slot.h.get());
        let scalar = [
            slot.f[0],
            slot.f[1],
            q[0],
            q[1],
            h[0],
            h[1],
            slot.fn_mag,
            out.ratio,
        ]
        .map(bits);
        let bad = out.ratio > limit || !slot.f.iter().all(|f| f.is_finite());
        for (name, o, x) in &builds {
            let lane = [
                o.fx[l], o.fy[l], o.qi[l], o.qj[l], o.hx[l], o.hy[l], o.fnm[l], o.ratio[l],
            ]
            .map(bits);
            prop_assert_eq!(scalar, lane, "{} lane {}", name, l);
            prop_assert_eq!(out.sliding, o.sliding[l], "{} lane {} sliding", name, l);
            prop_assert_eq!(bad, o.bad[l], "{} lane {} flag", name, l);
            if S::R::ON {
                let (sr, lr) = (bits(slot.r.get()), bits(x[l]));
                prop_assert_eq!(sr, lr, "{} lane {} rolling", name, l);
            }
        }
        seen[0] += (out.ratio > 0.0) as usize;
        seen[1] += out.sliding as usize;
    }
    Ok(seen)
}

/// 2,048 cases of 16 lanes, twenty kernels and up to three instruction sets, about
/// 1 s.
#[test]
fn lanes_equal_the_scalar_kernel_on_arbitrary_pairs() {
    let seen = std::cell::Cell::new([0usize; 2]);
    // Steps after a step of 0.5 to 2 times as long, or a run's first (no step before).
    let steps = (decades(-9.0, -3.0), prop_oneof![Just(0.0), 0.5..2.0f64])
        .prop_map(|(dt, prev)| (dt, dt * prev));
    let strategy = (law(), steps, 0.01..2.0f64, lanes());
    let n = check(2048, strategy, |(law, steps, limit, (p, xi))| {
        let s = lanes_equal_scalar::<FrictionSpin<Hertz, Sds>, true>(&law, steps, limit, &p, &xi)?;
        every_kernel!(lanes_equal_scalar, &law, steps, limit, &p, &xi);
        let t = seen.get();
        seen.set([t[0] + s[0], t[1] + s[1]]);
        Ok(())
    });
    // Touching and sliding lanes occurred many times (16 lanes a case).
    let [touching, sliding] = seen.get();
    assert!(touching > 2 * n && sliding > n / 5, "{touching} {sliding}");
}
