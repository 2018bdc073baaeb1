//! Rolling resistance: the spring–dashpot–slider of LAMMPS `rolling sds` in 2D. The
//! rolling displacement `xi` (m, along the contact's tangent) accumulates the relative
//! rolling velocity `v_r = R* (w_i - w_j)`; the rolling force `-k_r xi - gamma_r v_r` is
//! capped at `mu_r |F_n|` (the spring then set back so that spring and dashpot carry
//! the cap, as LAMMPS does), and gives the torques `+R* f_r` on the first body and
//! `-R* f_r` on the second. They do work `f_r v_r`: the spring stores `k_r xi^2 / 2`,
//! the dashpot and the slider dissipate. The energy balance books the two together
//! as the rolling resistance's dissipation: while the cap holds they act as one
//! element, and the spring, set back each step, can hold a force against the
//! dashpot's, so neither part alone is a dissipation.

use super::{KernelOut, LawParams, Nothing, Store1};

/// A rolling model, chosen at compile time: only engines whose scene asks for rolling
/// resistance carry its history and compute it.
pub(crate) trait RollingModel: Send + Sync + 'static {
    /// Whether contacts resist rolling.
    const ON: bool;
    /// Per-contact rolling displacement (zero-sized without rolling).
    type S: Store1;
}

/// No rolling resistance (the default).
pub(crate) struct NoRolling;
impl RollingModel for NoRolling {
    const ON: bool = false;
    type S = Nothing;
}

/// LAMMPS `rolling sds`: stiffness `k_r` (N/m), damping `gamma_r` (N s/m), limit
/// `mu_r` (dimensionless).
pub(crate) struct Sds;
impl RollingModel for Sds {
    const ON: bool = true;
    type S = f64;
}

/// The rolling force along the tangent and the new rolling displacement, from the
/// displacement `xi` before this evaluation, the rolling velocity `vr` integrated over
/// `hdt` and the cap `mu_r |F_n|`; returns whether it slides. Branch-free. With
/// `TRACK` the energy terms go to `out` (`dt` the coming step).
#[inline(always)]
pub(crate) fn sds<const TRACK: bool>(
    law: &LawParams,
    xi: f64,
    vr: f64,
    hdt: f64,
    dt: f64,
    cap: f64,
    out: &mut KernelOut,
) -> (f64, f64, bool) {
    let xi1 = xi + vr * hdt;
    let damp = -law.gamma_r * vr;
    let f = -law.kr * xi1 + damp;
    let sliding = f.abs() > cap;
    let fc = if sliding { cap.copysign(f) } else { f };
    // Sliding: the spring carries the cap less the dashpot's part.
    let xi2 = if sliding { -(fc - damp) / law.kr } else { xi1 };
    if TRACK {
        out.elastic_r = 0.5 * law.kr * xi2 * xi2;
        if sliding {
            // The cap holds spring and dashpot together, so the slider's dissipation
            // is the element's: the work the scheme books on the bodies over the
            // rolling increment `vr hdt`, with the force of the previous evaluation
            // taken as this one (the cap, as while the contact kept sliding), less
            // what the spring stored. Exact for sliding at a constant cap; a step
            // from sticking to sliding books one step's difference.
            out.slip_r = -fc * (vr * hdt) - 0.5 * law.kr * (xi2 * xi2 - xi * xi);
        } else {
            // Sticking: the dashpot dissipates, the spring stores.
            out.slip_r = law.gamma_r * vr * vr * dt;
        }
    }
    (fc, xi2, sliding)
}
