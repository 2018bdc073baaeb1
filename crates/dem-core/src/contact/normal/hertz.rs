//! Hertz, in the form of LAMMPS `pair gran/hertz/history` (SPEC Eq. 2): the elastic
//! normal force `kn sqrt(R*) delta^1.5` (`kn` in Pa), the tangential stiffness
//! `ks sqrt(delta R*)`, the optional normal dashpot `sqrt(delta R*) m_eff gamma_n`.

use super::NormalModel;
use crate::contact::LawParams;

/// The Hertz normal model (the default).
pub(crate) struct Hertz;

impl NormalModel for Hertz {
    const SHEAR_DASHPOT: bool = false;

    #[inline(always)]
    fn scale(delta: f64, rstar: f64) -> f64 {
        (delta * rstar).sqrt()
    }

    #[inline(always)]
    fn energy(f: f64, delta: f64) -> f64 {
        // The integral of kn sqrt(R*) d^1.5 from 0 to delta: 2/5 F delta.
        0.4 * f * delta
    }

    #[inline(always)]
    fn pair_damping(law: &LawParams, scale: f64, meff: f64) -> f64 {
        scale * meff * law.gamma_n
    }

    #[inline(always)]
    fn wall_damping(law: &LawParams, scale: f64, inv_m: f64) -> f64 {
        scale * law.gamma_n / inv_m
    }

    #[inline(always)]
    fn scan_stiffness(kn: f64, delta: f64, closing: f64, rstar: f64, meff: f64) -> [f64; 2] {
        let kk = kn * rstar.sqrt();
        let dp = delta.max(0.0);
        let sq = dp.sqrt();
        // The overlap the closing energy reaches: delta_e^2.5 = delta^2.5 +
        // 1.25 m* v^2 / (kn sqrt(R*)); its square root, (delta_e^2.5)^0.2.
        let pred = if closing > 0.0 {
            (dp * dp * sq + 1.25 * meff * closing * closing / kk).powf(0.2)
        } else {
            sq
        };
        [1.5 * kk * pred, 1.5 * kk * sq]
    }

    #[inline(always)]
    fn stiffness_at_force(kn: f64, rstar: f64, f: f64) -> f64 {
        // 1.5 kn sqrt(R* delta) with delta from F = kn sqrt(R*) delta^1.5.
        let kk = kn * rstar.sqrt();
        1.5 * kk.powf(2.0 / 3.0) * f.max(0.0).cbrt()
    }

    #[inline(always)]
    fn overlap_at_force(kn: f64, rstar: f64, f: f64) -> f64 {
        (f / (kn * rstar.sqrt())).powf(2.0 / 3.0)
    }

    #[inline(always)]
    fn stiffness_per_mass(inv_m: f64, kn: f64, delta: f64, rstar: f64) -> f64 {
        inv_m * 1.5 * (kn * rstar.sqrt()) * delta.sqrt()
    }
}
