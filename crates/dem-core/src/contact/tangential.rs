//! The tangential model: a spring on the displacement `DeltaS_t` accumulated since
//! the contact formed (its stiffness `ks s` from the normal model's scale `s`),
//! capped by Coulomb at `mu |F_n|`, and, where the normal model has one, a shear
//! dashpot beside it.

use super::KernelOut;

/// The tangential spring with its Coulomb cap. `h` is the history before this
/// evaluation, `vt` the tangential relative velocity of the first body at the contact,
/// integrated over `hdt`, `n` the normal, `kt` the stiffness now and `kt_old` the one
/// of the previous evaluation (read only for the energy terms, with `TRACK`). Returns
/// the spring's force on the first body, the new history and whether it slides.
///
/// Branch-free (the lane kernel runs it on lanes that are apart and selects zeros
/// after): the square root of a sticking contact is computed and not used.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn spring<const TRACK: bool>(
    h: [f64; 2],
    vt: [f64; 2],
    hdt: f64,
    n: [f64; 2],
    kt: f64,
    kt_old: f64,
    cap: f64,
    out: &mut KernelOut,
) -> ([f64; 2], [f64; 2], bool) {
    // Accumulate, then remove the component along the current normal (SPEC, LAMMPS).
    let s1 = [h[0] + vt[0] * hdt, h[1] + vt[1] * hdt];
    let sn = s1[0] * n[0] + s1[1] * n[1];
    let s = [s1[0] - sn * n[0], s1[1] - sn * n[1]];
    let ft = [-kt * s[0], -kt * s[1]];
    // Squares compared; sqrt of the sum of squares, not hypot: forces are far from
    // overflow, and libm's hypot was a quarter of the step time.
    let fs2 = ft[0] * ft[0] + ft[1] * ft[1];
    let sliding = fs2 > cap * cap;
    let fs = fs2.sqrt();
    let scale = if fs > 0.0 { cap / fs } else { 0.0 };
    // Sliding scales the spring back onto the Coulomb circle.
    let (s3, ft) = if sliding {
        ([s[0] * scale, s[1] * scale], [ft[0] * scale, ft[1] * scale])
    } else {
        (s, ft)
    };
    if TRACK {
        // Against the work v_in . (F_k dt + F_(k-1) dt) / 2 the scheme books, a spring
        // whose stiffness goes from kt_old to kt gains (kt - kt_old) S_new . S_old / 2
        // exactly; the projection removes kt_old |s1 - s2|^2 / 2 more.
        let s1_sq = s1[0] * s1[0] + s1[1] * s1[1];
        let s2_sq = s[0] * s[0] + s[1] * s[1];
        out.coupling =
            0.5 * kt_old * (s2_sq - s1_sq) + 0.5 * (kt - kt_old) * (s[0] * h[0] + s[1] * h[1]);
        if sliding {
            // What the scheme's work identity leaves to the slider: with s3 = scale s,
            // kt (1 - scale) s . (s3 + s_old) / 2 (for steady sliding, cap times the
            // slip length; zero when mu = 0, as no force did work).
            out.slip = 0.5 * kt * (1.0 - scale) * (s[0] * (s3[0] + h[0]) + s[1] * (s3[1] + h[1]));
        }
        out.elastic_t = 0.5 * kt * (s3[0] * s3[0] + s3[1] * s3[1]);
    }
    (ft, s3, sliding)
}

/// The shear dashpot's force on the first body, `-c vt` (PFC's linear model in its
/// default mode: active also while the spring slides, outside the Coulomb cap), and
/// with `TRACK` its dissipation over `dt` added to `out.viscous`.
#[inline(always)]
pub(crate) fn dashpot<const TRACK: bool>(
    c: f64,
    vt: [f64; 2],
    dt: f64,
    out: &mut KernelOut,
) -> [f64; 2] {
    if TRACK {
        out.viscous += c * (vt[0] * vt[0] + vt[1] * vt[1]) * dt;
    }
    [-c * vt[0], -c * vt[1]]
}

/// Energy released without work when a contact opens, against the scheme's work
/// identity: the spring held `kt_old |h|^2 / 2`, and its last force `-kt_old h` still
/// acts over this step's tangential slip `vt dt`. `vr` is the relative velocity of the
/// first body, `n` the normal, `ws` the spin term `w_i r_i + w_j r_j` (0 without
/// rotation).
#[inline(always)]
pub(crate) fn released(
    kt_old: f64,
    h: [f64; 2],
    vr: [f64; 2],
    n: [f64; 2],
    ws: f64,
    dt: f64,
) -> f64 {
    let vn = vr[0] * n[0] + vr[1] * n[1];
    let vt = [vr[0] - vn * n[0] - ws * n[1], vr[1] - vn * n[1] + ws * n[0]];
    -0.5 * kt_old * (h[0] * h[0] + h[1] * h[1] + (h[0] * vt[0] + h[1] * vt[1]) * dt)
}
