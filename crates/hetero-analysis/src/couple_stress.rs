//! Couple stress per particle and region, its quadratic invariants, and the volume-average size study (SPEC §6).

use std::f64::consts::PI;

use nalgebra::Matrix3;
use rayon::prelude::*;

use crate::contacts::{Contacts, Incidences};
use crate::error::{AnalysisError, Result};
use crate::geometry::Boundary;
use crate::neighbors::grid::Grid;
use crate::periodic::{Padded, PeriodicBox};
use crate::rng::SplitMix64;
use crate::stress::{DEFAULT_THICKNESS, Region, check_thickness, love_weber_stress};
use crate::validate;

/// `[sum_c r_cx M_c, sum_c r_cy M_c]` of each particle [N m^2], `M_c = (r_c x f_c)_z`.
fn couple_sums(positions: &[[f64; 2]], inc: &Incidences) -> Vec<[f64; 2]> {
    (0..positions.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|p| {
            let x = positions[p];
            inc.of(p).iter().fold([0.0, 0.0], |acc, c| {
                let r = inc.arm(x, c);
                let m = r[0] * c.force[1] - r[1] * c.force[0];
                [acc[0] + r[0] * m, acc[1] + r[1] * m]
            })
        })
        .collect()
}

fn check_particles(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    thickness: f64,
) -> Result<()> {
    validate::finite_points("positions", positions)?;
    validate::same_len("radii", radii.len(), "positions", positions.len())?;
    validate::positive_values("radii", radii)?;
    contacts.validate(positions.len())?;
    check_thickness(thickness)
}

/// Particle couple stress `mu_p = (1/(A_p t)) sum_c r_c M_c` with `M_c = (r_c x f_c)_z`,
/// `r_c` from the centre to the contact point (walls included; the minimum image in the
/// contacts' periodic box), `A_p = pi r^2`, thickness `t` [m]. Entry `[mu_13, mu_23]`
/// [N/m]; the other components vanish in 2D.
pub fn particle_couple_stress(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    thickness: f64,
) -> Result<Vec<[f64; 2]>> {
    check_particles(positions, radii, contacts, thickness)?;
    let inc = Incidences::new(positions.len(), contacts);
    Ok(couple_sums(positions, &inc)
        .into_iter()
        .zip(radii)
        .map(|(s, r)| {
            let a = PI * r * r * thickness;
            [s[0] / a, s[1] / a]
        })
        .collect())
}

/// Most radii of a size study [choice]: far more than a curve needs (the default is 50).
pub const MAX_RADII: usize = 10_000;
/// Most drawn centres of a size study [choice] (the default is 100).
pub const MAX_CENTRES: usize = 100_000;
/// Most circles (radii x centres) of a size study [choice]: each is a pass over the
/// particles, so 1e7 of them is hours on a paper-size specimen and the results'
/// arrays hold 1e7 values each.
pub const MAX_CIRCLES: usize = 10_000_000;

/// Couple stress and stress of a region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionCoupleStress {
    /// `[mu_13, mu_23]` of `mu_R = (1/A_R) sum_p A_p mu_p` [N/m].
    pub mu: [f64; 2],
    /// Love–Weber stress of the same particles, with its antisymmetric part.
    pub stress: crate::stress::RegionStress,
}

/// Region couple stress `mu_R = (1/A_R) sum_{p in R} A_p mu_p` (whole particles with centres
/// inside; in the contacts' periodic box, by [`Region::contains_periodic`]), together with
/// the region's Love–Weber stress `sigma_R`.
pub fn region_couple_stress(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    region: &Region,
    thickness: f64,
) -> Result<RegionCoupleStress> {
    check_particles(positions, radii, contacts, thickness)?;
    let stress = love_weber_stress(positions, contacts, region, thickness)?;
    let inc = Incidences::new(positions.len(), contacts);
    let sums = couple_sums(positions, &inc);
    let mut mu = [0.0, 0.0];
    for (p, s) in sums.iter().enumerate() {
        if region.contains_periodic(positions[p], &contacts.periodic) {
            mu[0] += s[0];
            mu[1] += s[1];
        }
    }
    let a = region.area() * thickness;
    Ok(RegionCoupleStress {
        mu: [mu[0] / a, mu[1] / a],
        stress,
    })
}

/// Region couple stress with arms measured from a common `origin` [m]:
/// `(1/(A_R t)) sum_{p in R} sum_c (x_c - origin) M_c`, moments still about each centre.
/// It differs from [`region_couple_stress`] by `(1/(A_R t)) sum_p (x_p - origin) sum_c M_c`,
/// so it is independent of `origin` (and equal to the particle form) exactly when every
/// particle's torque balances; the tests use it to check that property. In the contacts'
/// periodic box the arm is `r_c + (x_p - origin)`, both minimum images, so the split above
/// holds term by term.
pub fn region_couple_stress_about(
    positions: &[[f64; 2]],
    contacts: &Contacts<'_>,
    region: &Region,
    origin: [f64; 2],
    thickness: f64,
) -> Result<[f64; 2]> {
    validate::finite_points("positions", positions)?;
    contacts.validate(positions.len())?;
    region.validate_periodic(&contacts.periodic)?;
    validate::finite_points("origin", &[origin])?;
    check_thickness(thickness)?;
    let inc = Incidences::new(positions.len(), contacts);
    let periodic = contacts.periodic;
    let mut mu = [0.0, 0.0];
    let mut count = 0;
    for (p, x) in positions.iter().enumerate() {
        if !region.contains_periodic(*x, &periodic) {
            continue;
        }
        count += 1;
        let from_origin = periodic.delta(origin, *x);
        for c in inc.of(p) {
            let r = inc.arm(*x, c);
            let m = r[0] * c.force[1] - r[1] * c.force[0];
            if periodic.is_periodic() {
                mu[0] += (r[0] + from_origin[0]) * m;
                mu[1] += (r[1] + from_origin[1]) * m;
            } else {
                mu[0] += (c.point[0] - origin[0]) * m;
                mu[1] += (c.point[1] - origin[1]) * m;
            }
        }
    }
    if count == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "region",
            what: "particle centre",
        });
    }
    let a = region.area() * thickness;
    Ok([mu[0] / a, mu[1] / a])
}

/// The quadratic invariants of a couple-stress tensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoupleInvariants {
    /// `tr(mu mu^T)` [(N/m)^2].
    pub tr_mu_mu_t: f64,
    /// `tr(mu^2)` [(N/m)^2]; zero in 2D (checked, not assumed).
    pub tr_mu_squared: f64,
    /// `(tr mu)^2` [(N/m)^2]; zero in 2D.
    pub trace_squared: f64,
    /// `J = (mu_13^2 + mu_23^2)/2` [(N/m)^2], the live one in 2D.
    pub j: f64,
}

/// The three quadratic invariants of `mu` embedded in a 3x3 tensor (`mu_13 = mu[0]`,
/// `mu_23 = mu[1]`, all else 0), computed with general 3x3 algebra, and `J`.
pub fn couple_invariants(mu: [f64; 2]) -> CoupleInvariants {
    let mut m = Matrix3::<f64>::zeros();
    m[(0, 2)] = mu[0];
    m[(1, 2)] = mu[1];
    CoupleInvariants {
        tr_mu_mu_t: (m * m.transpose()).trace(),
        tr_mu_squared: (m * m).trace(),
        trace_squared: m.trace().powi(2),
        j: 0.5 * (mu[0] * mu[0] + mu[1] * mu[1]),
    }
}

/// Parameters of the couple-stress size study.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeStudyParams {
    /// Number of circle radii from `d` to the largest fitting one (>= 2). Default 50:
    /// a resolution of about R_max/50, finer than one diameter for the paper's specimen.
    pub n_radii: usize,
    /// Number of circle centres drawn when `centres` is `None` (>= 1). Default 100: the
    /// spread of `J(mu_R)` between centres is large, and 100 keeps the curve's relative
    /// standard error near 10 %.
    pub n_centres: usize,
    /// Explicit centres [m]; when `None`, `n_centres` are drawn uniformly (seeded) in the
    /// central part of the domain. Default `None`.
    pub centres: Option<Vec<[f64; 2]>>,
    /// Side of the central box the centres are drawn in, as a fraction of the domain's
    /// width and height, in (0, 1). Default 0.5: centres stay at least a quarter of the
    /// domain from each wall, so circles up to a quarter of the smaller side fit around
    /// every centre.
    pub centre_fraction: f64,
    /// Seed of the centre draw. Default 0.
    pub seed: u64,
    /// Characterization threshold on `J(mu_R) / J(mu_R at R = d)`, in (0, 1).
    /// Default 0.05 (SPEC §6 [choice]).
    pub threshold: f64,
    /// Out-of-plane thickness [m]. Default 1 m (SPEC §0).
    pub thickness: f64,
    /// Particle diameter `d` [m] for the smallest circle and the normalisation; `None`
    /// (default) takes the mean diameter.
    pub diameter: Option<f64>,
    /// Mean stress `p` [Pa] of the normalisation `(p d)^2`; `None` (default) takes `p` of
    /// the Love–Weber stress of all particles over the domain area.
    pub mean_stress: Option<f64>,
    /// Normalised `J(mu_R)/(p d)^2` at `R = d` at or below this counts as no couple stress
    /// (no characterization size, ratio NaN). Default 1e-20: frictionless contacts leave
    /// only the rounding of `r_c x f_c`, ~1e-16 of `|r||f|`, so `J/(p d)^2 ~ 1e-32`, while
    /// tangential forces of 1e-6 of the normal ones already give ~(1e-6)^2 = 1e-12.
    pub negligible_j: f64,
}

impl Default for SizeStudyParams {
    fn default() -> Self {
        Self {
            n_radii: 50,
            n_centres: 100,
            centres: None,
            centre_fraction: 0.5,
            seed: 0,
            threshold: 0.05,
            thickness: DEFAULT_THICKNESS,
            diameter: None,
            mean_stress: None,
            negligible_j: 1e-20,
        }
    }
}

impl SizeStudyParams {
    /// Checks every field that needs no particle ([`couple_stress_size_study`] calls
    /// it): `thickness` finite and `> 0`; `n_radii` 2 to [`MAX_RADII`]; without
    /// `centres`, `n_centres` 1 to [`MAX_CENTRES`] and `centre_fraction` in (0, 1); with
    /// them, at least one, all finite; at most [`MAX_CIRCLES`] circles; `threshold` in
    /// (0, 1); `diameter` and `mean_stress` finite and `> 0` when given; `negligible_j`
    /// finite and `>= 0`. The error names the field at fault.
    pub fn validate(&self) -> Result<()> {
        check_thickness(self.thickness)?;
        if !(2..=MAX_RADII).contains(&self.n_radii) {
            return Err(AnalysisError::InvalidParameter {
                argument: "n_radii",
                reason: format!("{} must be 2 to {MAX_RADII}", self.n_radii),
            });
        }
        match &self.centres {
            Some(c) => {
                if c.is_empty() {
                    return Err(AnalysisError::EmptyRegion {
                        argument: "centres",
                        what: "centre",
                    });
                }
                validate::finite_points("centres", c)?;
            }
            None => {
                if self.n_centres == 0 {
                    return Err(AnalysisError::InvalidParameter {
                        argument: "n_centres",
                        reason: "must be >= 1".into(),
                    });
                }
                if self.n_centres > MAX_CENTRES {
                    return Err(AnalysisError::InvalidParameter {
                        argument: "n_centres",
                        reason: format!("{} must be at most {MAX_CENTRES}", self.n_centres),
                    });
                }
                let f = self.centre_fraction;
                if !(f > 0.0 && f < 1.0) {
                    return Err(AnalysisError::InvalidParameter {
                        argument: "centre_fraction",
                        reason: format!("{f} must lie in (0, 1)"),
                    });
                }
            }
        }
        let circles = self
            .n_radii
            .saturating_mul(self.centres.as_ref().map_or(self.n_centres, |c| c.len()));
        if circles > MAX_CIRCLES {
            return Err(AnalysisError::InvalidParameter {
                argument: "n_radii",
                reason: format!(
                    "n_radii x centres = {circles} circles, more than {MAX_CIRCLES}: fewer radii or centres"
                ),
            });
        }
        if !(self.threshold > 0.0 && self.threshold < 1.0) {
            return Err(AnalysisError::InvalidParameter {
                argument: "threshold",
                reason: format!("{} must lie in (0, 1)", self.threshold),
            });
        }
        if let Some(d) = self.diameter {
            validate::positive_scalar("diameter", d)?;
        }
        if let Some(p) = self.mean_stress {
            validate::positive_scalar("mean_stress", p)?;
        }
        if !(self.negligible_j >= 0.0 && self.negligible_j.is_finite()) {
            return Err(AnalysisError::InvalidParameter {
                argument: "negligible_j",
                reason: format!("{} must be finite and >= 0", self.negligible_j),
            });
        }
        Ok(())
    }
}

/// The two volume-average curves and the characterization size.
#[derive(Debug, Clone, PartialEq)]
pub struct SizeStudy {
    /// Circle radii `R` [m], from `d` to the largest fitting around every centre.
    pub radii: Vec<f64>,
    /// Centres used [m].
    pub centres: Vec<[f64; 2]>,
    /// `J(mu_R) / (p d)^2`, the invariant of the average, averaged over centres.
    pub j_of_mean: Vec<f64>,
    /// `<J>_R / (p d)^2` with `<J>_R = (1/A_R) sum_p A_p J(mu_p)`, the average of the
    /// invariant, averaged over centres.
    pub mean_of_j: Vec<f64>,
    /// `j_of_mean[k] / j_of_mean[0]` (NaN everywhere when `j_of_mean[0]` is negligible).
    pub ratio: Vec<f64>,
    /// Smallest `R` beyond which `ratio` stays below `threshold` [m]; `None` when it never
    /// does within the radii, or when `J(mu_R)` at `R = d` is negligible (no couple stress;
    /// see [`SizeStudyParams::negligible_j`]).
    pub characterization_size: Option<f64>,
    /// The threshold used.
    pub threshold: f64,
    /// `d` used [m].
    pub diameter: f64,
    /// `p` used [Pa].
    pub mean_stress: f64,
}

impl SizeStudy {
    /// Characterization size in diameters, `R / d`.
    pub fn characterization_size_over_d(&self) -> Option<f64> {
        self.characterization_size.map(|r| r / self.diameter)
    }
}

/// The domain box: the walls' box, or the particles' bounding box grown by the largest
/// radius for other boundaries; along a periodic axis, the periodic interval.
fn domain_box(
    positions: &[[f64; 2]],
    radii: &[f64],
    boundary: &Boundary,
    periodic: &PeriodicBox,
) -> ([f64; 2], [f64; 2]) {
    let (mut lo, mut hi) = match boundary {
        Boundary::Box { min, max } => (*min, *max),
        _ => {
            let (lo, hi) = crate::geometry::bounding_box(positions);
            let r = radii.iter().copied().fold(0.0, f64::max);
            ([lo[0] - r, lo[1] - r], [hi[0] + r, hi[1] + r])
        }
    };
    for k in 0..2 {
        if let Some([a, b]) = periodic.axis(k) {
            (lo[k], hi[k]) = (a, b);
        }
    }
    (lo, hi)
}

/// Radius [m] of the largest circle around `c` inside the domain: to the walls, or to the
/// domain box for [`Boundary::None`]; along a periodic axis half the periodic length
/// instead (a wider circle would meet its own image).
fn room(
    c: [f64; 2],
    domain: &Boundary,
    (lo, hi): ([f64; 2], [f64; 2]),
    periodic: &PeriodicBox,
) -> f64 {
    if !periodic.is_periodic() {
        return domain.distance(c);
    }
    let mut r = 0.5 * periodic.min_length();
    match domain {
        Boundary::Walls(_) => r = r.min(domain.distance(c)),
        _ => {
            for k in (0..2).filter(|&k| periodic.axis(k).is_none()) {
                r = r.min((c[k] - lo[k]).min(hi[k] - c[k]).max(0.0));
            }
        }
    }
    r
}

/// Couple-stress size study (SPEC §6): around each centre, circles of radius `R` from `d`
/// to the largest that fits inside the walls around every centre; for each, the region
/// couple stress `mu_R` and the volume average of the particle invariant. Reports the two
/// curves, normalised by `(p d)^2`, and the characterization size.
///
/// In the contacts' periodic box ([`Contacts::with_periodic`]) the arms are minimum
/// images, a circle takes the particles whose nearest image lies inside it (circles cross
/// the periodic sides), the domain spans the periodic interval along a periodic axis, and
/// the largest radius is bounded there by half the periodic length rather than by walls
/// (a [`Boundary::Box`]'s sides along a periodic axis are not walls).
///
/// Each centre's particles are binned once by distance and the shells summed outward, so a
/// centre costs O(particles within R_max); centres run in parallel, each summed in a fixed
/// order, and the curves average the centres sequentially.
pub fn couple_stress_size_study(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    boundary: &Boundary,
    params: &SizeStudyParams,
) -> Result<SizeStudy> {
    check_particles(positions, radii, contacts, params.thickness)?;
    boundary.validate()?;
    let n = positions.len();
    if n == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "positions",
            what: "particle",
        });
    }
    params.validate()?;
    let d = match params.diameter {
        Some(d) => d,
        None => 2.0 * radii.iter().sum::<f64>() / n as f64,
    };
    let periodic = contacts.periodic;
    let (lo, hi) = domain_box(positions, radii, boundary, &periodic);
    let p = match params.mean_stress {
        Some(p) => p,
        None => {
            let area = (hi[0] - lo[0]) * (hi[1] - lo[1]);
            let s =
                love_weber_stress(positions, contacts, &Region::All { area }, params.thickness)?;
            let p = s.p();
            if p.is_nan() || p <= 0.0 {
                return Err(AnalysisError::InvalidParameter {
                    argument: "mean_stress",
                    reason: format!(
                        "the specimen's mean stress is {p} Pa (not compressive); pass it explicitly"
                    ),
                });
            }
            p
        }
    };
    let centres = match &params.centres {
        Some(c) => c.clone(),
        None => {
            let f = params.centre_fraction;
            let mut rng = SplitMix64::new(params.seed);
            let c = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])];
            let h = [0.5 * f * (hi[0] - lo[0]), 0.5 * f * (hi[1] - lo[1])];
            (0..params.n_centres)
                .map(|_| {
                    [
                        rng.uniform(c[0] - h[0], c[0] + h[0]),
                        rng.uniform(c[1] - h[1], c[1] + h[1]),
                    ]
                })
                .collect()
        }
    };
    let domain = match boundary {
        Boundary::None => Boundary::Box { min: lo, max: hi },
        b => b.clone(),
    };
    let r_max = centres
        .iter()
        .map(|&c| room(c, &domain, (lo, hi), &periodic))
        .fold(f64::INFINITY, f64::min);
    if r_max.is_nan() || r_max <= d {
        return Err(AnalysisError::InvalidParameter {
            argument: "centres",
            reason: format!(
                "the largest circle fitting around every centre ({r_max} m) is not larger than d = {d} m"
            ),
        });
    }
    let nr = params.n_radii;
    let dr = (r_max - d) / (nr - 1) as f64;
    let rad: Vec<f64> = (0..nr)
        .map(|k| {
            if k == nr - 1 {
                r_max
            } else {
                d + k as f64 * dr
            }
        })
        .collect();

    let inc = Incidences::new(n, contacts);
    // A_p mu_p = sum r M / t, and A_p J(mu_p) for each particle.
    let t = params.thickness;
    let sums = couple_sums(positions, &inc);
    let weighted_mu: Vec<[f64; 2]> = sums.iter().map(|s| [s[0] / t, s[1] / t]).collect();
    let weighted_j: Vec<f64> = sums
        .iter()
        .zip(radii)
        .map(|(s, r)| {
            let a = PI * r * r;
            let mu = [s[0] / (a * t), s[1] / (a * t)];
            a * 0.5 * (mu[0] * mu[0] + mu[1] * mu[1])
        })
        .collect();
    // In a periodic box the circles search the positions padded with their images within
    // r_max of the box (r_max <= half a periodic length, so one image per axis suffices).
    let pad = periodic
        .is_periodic()
        .then(|| Padded::new(positions, &periodic, r_max));
    let grid = match &pad {
        Some(pad) => Grid::new(&pad.points, 2.0),
        None => Grid::new(positions, 2.0),
    };
    let per_centre: Vec<(Vec<f64>, Vec<f64>)> = centres
        .par_iter()
        .map(|&c| {
            let mut mu_bins = vec![[0.0f64; 2]; nr];
            let mut j_bins = vec![0.0f64; nr];
            let mut bin = |q: usize, d2: f64| {
                let dist = d2.sqrt();
                // Smallest k with rad[k] >= dist.
                let mut k = if dist <= d {
                    0
                } else {
                    (((dist - d) / dr).ceil() as usize).min(nr - 1)
                };
                while k > 0 && rad[k - 1] >= dist {
                    k -= 1;
                }
                while k < nr && rad[k] < dist {
                    k += 1;
                }
                if k < nr {
                    mu_bins[k][0] += weighted_mu[q][0];
                    mu_bins[k][1] += weighted_mu[q][1];
                    j_bins[k] += weighted_j[q];
                }
            };
            match &pad {
                None => grid.for_each_within(c, r_max, bin),
                Some(pad) => {
                    // Particles in index order, each once (two images of one particle are
                    // a box length apart, so both fall inside only on the rim at r_max =
                    // L/2; the nearer counts).
                    let mut hits = Vec::new();
                    grid.for_each_within(periodic.wrap(c), r_max, |slot, d2| {
                        hits.push((pad.source[slot], d2));
                    });
                    hits.sort_unstable_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
                    hits.dedup_by_key(|h| h.0);
                    for (q, d2) in hits {
                        bin(q, d2);
                    }
                }
            }
            let (mut m, mut jj) = ([0.0f64; 2], 0.0f64);
            let mut j_mean = Vec::with_capacity(nr);
            let mut mean_j = Vec::with_capacity(nr);
            for k in 0..nr {
                m[0] += mu_bins[k][0];
                m[1] += mu_bins[k][1];
                jj += j_bins[k];
                let a = PI * rad[k] * rad[k];
                let mu = [m[0] / a, m[1] / a];
                j_mean.push(0.5 * (mu[0] * mu[0] + mu[1] * mu[1]));
                mean_j.push(jj / a);
            }
            (j_mean, mean_j)
        })
        .collect();
    let norm = (p * d).powi(2);
    let nc = centres.len() as f64;
    let mut j_of_mean = vec![0.0; nr];
    let mut mean_of_j = vec![0.0; nr];
    for (jm, mj) in &per_centre {
        for k in 0..nr {
            j_of_mean[k] += jm[k];
            mean_of_j[k] += mj[k];
        }
    }
    for k in 0..nr {
        j_of_mean[k] /= nc * norm;
        mean_of_j[k] /= nc * norm;
    }
    let (ratio, characterization_size) = if j_of_mean[0] > params.negligible_j {
        let ratio: Vec<f64> = j_of_mean.iter().map(|j| j / j_of_mean[0]).collect();
        let mut first = None;
        for k in (0..nr).rev() {
            if ratio[k] < params.threshold {
                first = Some(k);
            } else {
                break;
            }
        }
        (ratio, first.map(|k| rad[k]))
    } else {
        (vec![f64::NAN; nr], None)
    };
    Ok(SizeStudy {
        radii: rad,
        centres,
        j_of_mean,
        mean_of_j,
        ratio,
        characterization_size,
        threshold: params.threshold,
        diameter: d,
        mean_stress: p,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn argument(p: &SizeStudyParams) -> &'static str {
        match p.validate() {
            Err(e) => e.argument(),
            Ok(()) => panic!("{p:?} accepted"),
        }
    }

    #[test]
    fn params_validate_names_each_bad_field() {
        let d = SizeStudyParams::default();
        assert_eq!(d.validate(), Ok(()));
        let with = |f: &dyn Fn(&mut SizeStudyParams)| {
            let mut p = SizeStudyParams::default();
            f(&mut p);
            p
        };
        let cases: Vec<(SizeStudyParams, &str)> = vec![
            (with(&|p| p.thickness = 0.0), "thickness"),
            (with(&|p| p.thickness = f64::NAN), "thickness"),
            (with(&|p| p.n_radii = 1), "n_radii"),
            (with(&|p| p.n_radii = MAX_RADII + 1), "n_radii"),
            (with(&|p| p.n_centres = 0), "n_centres"),
            (with(&|p| p.n_centres = MAX_CENTRES + 1), "n_centres"),
            (with(&|p| p.centre_fraction = 1.0), "centre_fraction"),
            (with(&|p| p.centres = Some(Vec::new())), "centres"),
            (
                with(&|p| p.centres = Some(vec![[0.0, f64::NAN]])),
                "centres",
            ),
            (
                with(&|p| {
                    p.n_radii = MAX_RADII;
                    p.n_centres = MAX_CENTRES;
                }),
                "n_radii",
            ),
            (with(&|p| p.threshold = 0.0), "threshold"),
            (with(&|p| p.threshold = 1.0), "threshold"),
            (with(&|p| p.threshold = f64::NAN), "threshold"),
            (with(&|p| p.diameter = Some(-1.0)), "diameter"),
            (with(&|p| p.mean_stress = Some(0.0)), "mean_stress"),
            (with(&|p| p.negligible_j = -1.0), "negligible_j"),
        ];
        for (p, name) in &cases {
            assert_eq!(argument(p), *name, "{p:?}");
        }
        // Explicit centres make `n_centres` and `centre_fraction` unused.
        let explicit = with(&|p| {
            p.centres = Some(vec![[0.0, 0.0]]);
            p.n_centres = 0;
            p.centre_fraction = 2.0;
        });
        assert_eq!(explicit.validate(), Ok(()));
    }
}
