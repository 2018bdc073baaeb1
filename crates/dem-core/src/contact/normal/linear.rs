//! The linear spring–dashpot of PFC's linear model (and LAMMPS `gran/hooke/history`):
//! the elastic normal force `kn delta` and the tangential spring `ks` (both in N/m),
//! with normal and shear dashpots of critical damping ratios `beta_n`, `beta_s`:
//! `c = 2 beta sqrt(m_eff k)`. A contact of mass `m_eff` then rings at
//! `omega = sqrt(kn / m_eff)` for `pi sqrt(1 - beta_n^2) / omega` and leaves at
//! `exp(-pi beta_n / sqrt(1 - beta_n^2))` of its approach speed.

use super::NormalModel;
use crate::contact::LawParams;

/// The linear normal model.
pub(crate) struct Linear;

impl NormalModel for Linear {
    const SHEAR_DASHPOT: bool = true;

    #[inline(always)]
    fn scale(_delta: f64, _rstar: f64) -> f64 {
        1.0
    }

    #[inline(always)]
    fn energy(f: f64, delta: f64) -> f64 {
        0.5 * f * delta
    }

    #[inline(always)]
    fn pair_damping(law: &LawParams, _scale: f64, meff: f64) -> f64 {
        2.0 * law.beta_n * (meff * law.kn).sqrt()
    }

    #[inline(always)]
    fn wall_damping(law: &LawParams, _scale: f64, inv_m: f64) -> f64 {
        2.0 * law.beta_n * (law.kn / inv_m).sqrt()
    }

    #[inline(always)]
    fn shear_damping(law: &LawParams, _scale: f64, meff: f64) -> f64 {
        2.0 * law.beta_s * (meff * law.ks).sqrt()
    }

    #[inline(always)]
    fn scan_stiffness(kn: f64, delta: f64, closing: f64, _rstar: f64, _meff: f64) -> [f64; 2] {
        // A closing pair of the list may touch before the next scan: it counts.
        let now = if delta > 0.0 { kn } else { 0.0 };
        let pred = if delta > 0.0 || closing > 0.0 {
            kn
        } else {
            0.0
        };
        [pred, now]
    }

    #[inline(always)]
    fn stiffness_at_force(kn: f64, _rstar: f64, _f: f64) -> f64 {
        kn
    }

    #[inline(always)]
    fn overlap_at_force(kn: f64, _rstar: f64, f: f64) -> f64 {
        f / kn
    }

    #[inline(always)]
    fn stiffness_per_mass(inv_m: f64, kn: f64, _delta: f64, _rstar: f64) -> f64 {
        inv_m * kn
    }
}
