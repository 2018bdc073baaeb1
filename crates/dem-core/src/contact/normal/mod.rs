//! Normal contact models: the elastic normal force with its stiffness and energy, and
//! the normal (and, where the model has one, tangential) dashpot. Every consumer of
//! the normal law asks the model: the pair and wall kernels, the time-step scan, the
//! servo's wall stiffness, the estimate before any contact exists and the reference
//! problems of [`crate::validation`].
//!
//! Adding a model is a file here implementing [`NormalModel`] and one line in
//! [`crate::sim`]'s `engine_for`, where the scene's [`crate::ContactModel`] chooses it.

mod hertz;
mod linear;

pub(crate) use hertz::Hertz;
pub(crate) use linear::Linear;

use super::LawParams;

/// A normal contact model, chosen at compile time (the engine is specialised to it).
///
/// Every model writes its elastic normal force as `kn delta s` with a stiffness scale
/// `s(delta, R*)`, and the tangential spring's stiffness as `ks s`: Hertz's
/// `s = sqrt(delta R*)` (LAMMPS `gran/hertz/history`), the linear model's `s = 1`
/// (LAMMPS `gran/hooke/history`, PFC's linear model).
pub(crate) trait NormalModel: Send + Sync + 'static {
    /// Whether the tangential force has a dashpot besides its spring.
    const SHEAR_DASHPOT: bool;

    /// The stiffness scale `s` at overlap `delta >= 0`.
    fn scale(delta: f64, rstar: f64) -> f64;

    /// Elastic energy of the normal spring carrying the elastic force `f` at overlap
    /// `delta`, J.
    fn energy(f: f64, delta: f64) -> f64;

    /// Coefficient `c` of the normal dashpot of a disk–disk contact of effective mass
    /// `meff`, N s/m: the normal force gets `c v_n` (`v_n > 0` closing).
    fn pair_damping(law: &LawParams, scale: f64, meff: f64) -> f64;

    /// The same against a wall, for a disk of inverse mass `inv_m` (written apart so
    /// each model keeps its own order of operations).
    fn wall_damping(law: &LawParams, scale: f64, inv_m: f64) -> f64;

    /// Coefficient of the tangential dashpot, N s/m (read only when
    /// [`NormalModel::SHEAR_DASHPOT`]).
    #[inline(always)]
    fn shear_damping(_law: &LawParams, _scale: f64, _meff: f64) -> f64 {
        0.0
    }

    /// Tangent stiffness `dF/d delta` now (`[1]`) and at the overlap the contact would
    /// reach if its closing kinetic energy `meff closing^2 / 2` were stored in the
    /// spring (`[0]`; `closing <= 0` predicts the current one), N/m. The time-step
    /// scan sums them per particle; pairs of the list that are apart give 0 now.
    fn scan_stiffness(kn: f64, delta: f64, closing: f64, rstar: f64, meff: f64) -> [f64; 2];

    /// Tangent stiffness of a contact of effective radius `rstar` carrying the normal
    /// force `f > 0`, N/m (the servo's wall stiffness).
    fn stiffness_at_force(kn: f64, rstar: f64, f: f64) -> f64;

    /// The overlap at which the elastic force is `f`, m (the time step before any
    /// contact exists).
    fn overlap_at_force(kn: f64, rstar: f64, f: f64) -> f64;

    /// `inv_m` times the tangent stiffness at overlap `delta > 0`: the square of the
    /// contact's angular frequency on a body of inverse mass `inv_m`, 1/s^2.
    fn stiffness_per_mass(inv_m: f64, kn: f64, delta: f64, rstar: f64) -> f64;
}
