//! Love–Weber stress of regions and particles, its antisymmetric part, principal values, p and q.

use std::f64::consts::PI;

use rayon::prelude::*;

use crate::contacts::{Contacts, Incidences};
use crate::error::{AnalysisError, Result};
use crate::geometry::{Mat2, Principal, ZERO2, add, outer, principal_stress, scale, skew};
use crate::periodic::PeriodicBox;
use crate::validate;

/// A region of the specimen: the particles whose **centres** lie inside belong to it whole.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Region {
    /// Every particle, with the region's area given [m^2] (e.g. the box between the walls).
    All {
        /// In-plane area [m^2].
        area: f64,
    },
    /// A circle (centre inside when `|x - centre| <= radius`).
    Circle {
        /// Centre [m].
        centre: [f64; 2],
        /// Radius [m].
        radius: f64,
    },
    /// An axis-aligned rectangle (bounds inclusive).
    Rect {
        /// Lower-left corner [m].
        min: [f64; 2],
        /// Upper-right corner [m].
        max: [f64; 2],
    },
}

impl Region {
    /// In-plane area [m^2].
    pub fn area(&self) -> f64 {
        match *self {
            Region::All { area } => area,
            Region::Circle { radius, .. } => PI * radius * radius,
            Region::Rect { min, max } => (max[0] - min[0]) * (max[1] - min[1]),
        }
    }

    /// True when a centre at `x` belongs to the region.
    pub fn contains(&self, x: [f64; 2]) -> bool {
        match *self {
            Region::All { .. } => true,
            Region::Circle { centre, radius } => {
                let (dx, dy) = (x[0] - centre[0], x[1] - centre[1]);
                dx * dx + dy * dy <= radius * radius
            }
            Region::Rect { min, max } => {
                x[0] >= min[0] && x[0] <= max[0] && x[1] >= min[1] && x[1] <= max[1]
            }
        }
    }

    /// The reference point of a bounded region (circle centre, rectangle middle).
    fn centre(&self) -> Option<[f64; 2]> {
        match *self {
            Region::All { .. } => None,
            Region::Circle { centre, .. } => Some(centre),
            Region::Rect { min, max } => Some([0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])]),
        }
    }

    /// True when a centre at `x` belongs to the region in a periodic box: when the image of
    /// `x` nearest to the region's middle lies inside (the region may straddle a side or
    /// lie outside the box). Without a periodic axis this is [`Region::contains`].
    pub fn contains_periodic(&self, x: [f64; 2], periodic: &PeriodicBox) -> bool {
        match self.centre() {
            Some(c) if periodic.is_periodic() => {
                let d = periodic.delta(c, x);
                self.contains([c[0] + d[0], c[1] + d[1]])
            }
            _ => self.contains(x),
        }
    }

    /// [`Region::validate`], and along each periodic axis an extent of at most one box
    /// length (so a particle enters through one image at most).
    pub(crate) fn validate_periodic(&self, periodic: &PeriodicBox) -> Result<()> {
        self.validate()?;
        let extent = match *self {
            Region::All { .. } => return Ok(()),
            Region::Circle { radius, .. } => [2.0 * radius; 2],
            Region::Rect { min, max } => [max[0] - min[0], max[1] - min[1]],
        };
        for (k, l) in periodic.lengths().into_iter().enumerate() {
            if let Some(l) = l
                && extent[k] > l
            {
                return Err(AnalysisError::InvalidParameter {
                    argument: "region",
                    reason: format!(
                        "{self:?} spans {} m along {}, more than the periodic length {l} m",
                        extent[k],
                        ["x", "y"][k]
                    ),
                });
            }
        }
        Ok(())
    }

    pub(crate) fn validate(&self) -> Result<()> {
        let ok = match *self {
            Region::All { area } => area.is_finite() && area > 0.0,
            Region::Circle { centre, radius } => {
                centre.iter().all(|v| v.is_finite()) && radius.is_finite() && radius > 0.0
            }
            Region::Rect { min, max } => {
                min.iter().chain(&max).all(|v| v.is_finite()) && max[0] > min[0] && max[1] > min[1]
            }
        };
        if ok {
            Ok(())
        } else {
            Err(AnalysisError::InvalidParameter {
                argument: "region",
                reason: format!("{self:?} must be finite with a positive area"),
            })
        }
    }
}

/// The stress of a region.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RegionStress {
    /// Love–Weber stress, **tension-positive** [Pa]; not symmetrised.
    pub tensor: Mat2,
    /// Antisymmetric part `(sigma_xy - sigma_yx)/2` [Pa]; zero when every particle's
    /// torque balances.
    pub antisymmetric: f64,
    /// Principal values (compression-positive) and major direction of the symmetric part.
    pub principal: Principal,
    /// Particles counted.
    pub n_particles: usize,
}

impl RegionStress {
    fn from_tensor(tensor: Mat2, n_particles: usize) -> Self {
        Self {
            tensor,
            antisymmetric: skew(tensor),
            principal: principal_stress(tensor),
            n_particles,
        }
    }
    /// Mean stress `p` [Pa], compression-positive.
    pub fn p(&self) -> f64 {
        self.principal.p()
    }
    /// Deviator `q = sigma_1 - sigma_3` [Pa].
    pub fn q(&self) -> f64 {
        self.principal.q()
    }
}

/// The out-of-plane thickness [m] of the 2D stresses by default: 1 m (SPEC §0), so a
/// stress is a force per unit length divided by 1 m. The default of every analysis
/// with a `thickness`.
pub const DEFAULT_THICKNESS: f64 = 1.0;

/// Checks an out-of-plane `thickness` [m]: finite and `> 0` (every stress divides by
/// it). Each analysis with a thickness calls it; the error names `thickness`.
pub fn check_thickness(thickness: f64) -> Result<()> {
    validate::positive_scalar("thickness", thickness)
}

/// `sum_c r_c (x) f_c` of every particle [N m], tension-positive: `r_c` from the centre to
/// the contact point (the minimum image in the contacts' periodic box), `f_c` the force on
/// the particle, wall contacts included. Summed in a fixed order (pair contacts by index,
/// then wall contacts).
pub fn particle_moment_sums(positions: &[[f64; 2]], contacts: &Contacts<'_>) -> Result<Vec<Mat2>> {
    validate::finite_points("positions", positions)?;
    contacts.validate(positions.len())?;
    let inc = Incidences::new(positions.len(), contacts);
    Ok(moment_sums(positions, &inc))
}

pub(crate) fn moment_sums(positions: &[[f64; 2]], inc: &Incidences) -> Vec<Mat2> {
    (0..positions.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|p| {
            let x = positions[p];
            inc.of(p)
                .iter()
                .fold(ZERO2, |acc, c| add(acc, outer(inc.arm(x, c), c.force)))
        })
        .collect()
}

/// Particle stress `sigma_p = (1/(A_p t)) sum_c r_c (x) f_c` [Pa], tension-positive, with
/// `A_p = pi r^2` and out-of-plane `thickness` `t` [m] (1 m by the 2D convention of SPEC §0).
pub fn particle_stress(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    thickness: f64,
) -> Result<Vec<Mat2>> {
    validate::same_len("radii", radii.len(), "positions", positions.len())?;
    validate::positive_values("radii", radii)?;
    check_thickness(thickness)?;
    let sums = particle_moment_sums(positions, contacts)?;
    Ok(sums
        .into_iter()
        .zip(radii)
        .map(|(s, r)| scale(s, 1.0 / (PI * r * r * thickness)))
        .collect())
}

/// Love–Weber stress of a region, particle-sum form:
/// `sigma = (1/(A t)) sum_{p in region} sum_c r_c (x) f_c` [Pa], tension-positive, wall
/// contacts included; `A` is the region's area and `t` the thickness [m]. In the
/// contacts' periodic box the arms are minimum images and a particle belongs to the region
/// when its image nearest the region does ([`Region::contains_periodic`]).
///
/// Errors: invalid contacts or region (in a periodic box, a region wider than the box
/// along a periodic axis), a region holding no particle.
pub fn love_weber_stress(
    positions: &[[f64; 2]],
    contacts: &Contacts<'_>,
    region: &Region,
    thickness: f64,
) -> Result<RegionStress> {
    contacts.periodic.validate()?;
    region.validate_periodic(&contacts.periodic)?;
    check_thickness(thickness)?;
    let sums = particle_moment_sums(positions, contacts)?;
    let inside = |p: usize| {
        Ok(
            if region.contains_periodic(positions[p], &contacts.periodic) {
                1.0
            } else {
                0.0
            },
        )
    };
    weighted_region_stress(&sums, inside, region, thickness, "particle centre")
}

/// `(1/(A t)) sum_p w_p s_p` over the particles of weight `w_p > 0` (a weight of 1
/// adds `s_p` exactly); `what` names what an empty region lacks.
fn weighted_region_stress(
    sums: &[Mat2],
    weight: impl Fn(usize) -> Result<f64>,
    region: &Region,
    thickness: f64,
    what: &'static str,
) -> Result<RegionStress> {
    let mut total = ZERO2;
    let mut count = 0;
    for (p, s) in sums.iter().enumerate() {
        let w = weight(p)?;
        if w > 0.0 {
            total = add(total, scale(*s, w));
            count += 1;
        }
    }
    if count == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "region",
            what,
        });
    }
    Ok(RegionStress::from_tensor(
        scale(total, 1.0 / (region.area() * thickness)),
        count,
    ))
}

/// How a region counts the particles its edges cut.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Weighting {
    /// A particle belongs whole when its centre lies inside ([`Region::contains`]).
    #[default]
    Centre,
    /// A particle counts by the fraction of its disk inside a rectangle: the product of
    /// its two axis-wise fractions (exact on the edges, within a sliver's area at the
    /// corners), so the estimate does not jump as centres cross the edges. The
    /// engine's interior stress (`dem_core::Simulation::love_weber_stress`, the
    /// `interior_*` columns of a run) is weighted so.
    Area,
}

/// Fraction of a disk of radius `r` whose centre lies `a` inside one edge and `b`
/// inside the opposite one (negative: outside), between the two edges.
pub fn strip_fraction(a: f64, b: f64, r: f64) -> f64 {
    // Fraction of the disk beyond a chord at distance d >= 0 from the centre.
    fn cap(d: f64, r: f64) -> f64 {
        if d >= r {
            return 0.0;
        }
        let u = d / r;
        (u.acos() - u * (1.0 - u * u).sqrt()) / PI
    }
    let out = |d: f64| {
        if d >= 0.0 {
            cap(d, r)
        } else {
            1.0 - cap(-d, r)
        }
    };
    (1.0 - out(a) - out(b)).max(0.0)
}

/// [`love_weber_stress`] with the particles cut by the region's edges counted as
/// `weighting` says: [`Weighting::Centre`] is [`love_weber_stress`];
/// [`Weighting::Area`] needs the `radii` and a [`Region::Rect`] (or [`Region::All`],
/// where every weight is 1), and no periodic axis.
pub fn love_weber_stress_weighted(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    region: &Region,
    thickness: f64,
    weighting: Weighting,
) -> Result<RegionStress> {
    if weighting == Weighting::Centre {
        return love_weber_stress(positions, contacts, region, thickness);
    }
    validate::same_len("radii", radii.len(), "positions", positions.len())?;
    validate::positive_values("radii", radii)?;
    contacts.periodic.validate()?;
    if contacts.periodic.x.is_some() || contacts.periodic.y.is_some() {
        return Err(AnalysisError::InvalidParameter {
            argument: "weighting",
            reason: "area weighting is not defined across periodic sides: use the centre rule"
                .into(),
        });
    }
    let weight = |p: usize| -> Result<f64> {
        let [x, y] = positions[p];
        let r = radii[p];
        match *region {
            Region::All { .. } => Ok(1.0),
            Region::Rect { min, max } => Ok(strip_fraction(x - min[0], max[0] - x, r)
                * strip_fraction(y - min[1], max[1] - y, r)),
            Region::Circle { .. } => Err(AnalysisError::InvalidParameter {
                argument: "weighting",
                reason:
                    "area weighting is defined for rectangles: use the centre rule for a circle"
                        .into(),
            }),
        }
    };
    region.validate_periodic(&contacts.periodic)?;
    check_thickness(thickness)?;
    let sums = particle_moment_sums(positions, contacts)?;
    weighted_region_stress(&sums, weight, region, thickness, "particle")
}

/// Love–Weber stress of the whole specimen, contact-sum form: each pair contributes
/// `(x_j - x_i) (x) f_ij` (branch vector times the force on `i`), each wall contact
/// `(x_c - x_p) (x) f`; divided by `area * thickness`. Algebraically equal to
/// [`love_weber_stress`] with [`Region::All`], for any forces. In the contacts' periodic
/// box both vectors are minimum images (in a periodic cell the contact sum is the
/// standard form: it needs no particle to be whole).
pub fn love_weber_contact_sum(
    positions: &[[f64; 2]],
    contacts: &Contacts<'_>,
    area: f64,
    thickness: f64,
) -> Result<RegionStress> {
    validate::finite_points("positions", positions)?;
    contacts.validate(positions.len())?;
    validate::positive_scalar("area", area)?;
    check_thickness(thickness)?;
    let mut total = ZERO2;
    for (c, &[i, j]) in contacts.pairs.iter().enumerate() {
        let l = contacts.arm(positions[i], positions[j]);
        total = add(total, outer(l, contacts.forces[c]));
    }
    for (w, &p) in contacts.wall_particles.iter().enumerate() {
        let r = contacts.arm(positions[p], contacts.wall_points[w]);
        total = add(total, outer(r, contacts.wall_forces[w]));
    }
    Ok(RegionStress::from_tensor(
        scale(total, 1.0 / (area * thickness)),
        positions.len(),
    ))
}

/// Boundary (wall-force) stress `(1/(A t)) sum_walls x_c (x) f_c` [Pa], tension-positive,
/// from the wall contacts alone. In static equilibrium (every particle's forces and
/// torques balanced) it equals the Love–Weber stress of the whole specimen, and it does not
/// depend on the coordinate origin because the wall forces then sum to zero. Walls see
/// nothing of the forces carried across periodic sides, so its components along a
/// periodic axis are not the specimen's stress; the contacts' periodic box is not used.
pub fn wall_stress(contacts: &Contacts<'_>, area: f64, thickness: f64) -> Result<RegionStress> {
    let w = contacts.wall_particles.len();
    validate::same_len(
        "wall_points",
        contacts.wall_points.len(),
        "wall_particles",
        w,
    )?;
    validate::same_len(
        "wall_forces",
        contacts.wall_forces.len(),
        "wall_particles",
        w,
    )?;
    validate::finite_points("wall_points", contacts.wall_points)?;
    validate::finite_points("wall_forces", contacts.wall_forces)?;
    validate::positive_scalar("area", area)?;
    check_thickness(thickness)?;
    if w == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "wall_particles",
            what: "wall contact",
        });
    }
    let total = (0..w).fold(ZERO2, |acc, k| {
        add(acc, outer(contacts.wall_points[k], contacts.wall_forces[k]))
    });
    Ok(RegionStress::from_tensor(
        scale(total, 1.0 / (area * thickness)),
        0,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two disks pressed together along x by a wall on each side: 10 N everywhere.
    #[test]
    fn two_disks_between_walls() {
        let pos = [[0.5, 0.5], [1.5, 0.5]];
        let pairs = [[0, 1]];
        let pts = [[1.0, 0.5]];
        let f = [[-10.0, 0.0]]; // on 0 from 1: pushes 0 to -x (compression)
        let wp = [0, 1];
        let wpts = [[0.0, 0.5], [2.0, 0.5]];
        let wf = [[10.0, 0.0], [-10.0, 0.0]];
        let c = Contacts::new(&pairs, &pts, &f).with_walls(&wp, &wpts, &wf);
        let area = 2.0; // 2 m x 1 m box
        let lw = love_weber_stress(&pos, &c, &Region::All { area }, 1.0).unwrap();
        // Each disk: r = 0.5 m both sides, force 10 N inward: sum r (x) f = -10 N m (xx).
        // Two disks: -20 N m over 2 m^2 -> sigma_xx = -10 Pa (compression 10 Pa).
        assert!((lw.tensor[0][0] + 10.0).abs() < 1e-12);
        assert_eq!(lw.principal.sigma1, 10.0);
        assert!(lw.principal.angle1.abs() < 1e-15);
        let cs = love_weber_contact_sum(&pos, &c, area, 1.0).unwrap();
        let ws = wall_stress(&c, area, 1.0).unwrap();
        for k in 0..2 {
            for l in 0..2 {
                assert!((cs.tensor[k][l] - lw.tensor[k][l]).abs() < 1e-12);
                assert!((ws.tensor[k][l] - lw.tensor[k][l]).abs() < 1e-12);
            }
        }
        assert!(matches!(
            love_weber_stress(
                &pos,
                &c,
                &Region::Circle {
                    centre: [9.0, 9.0],
                    radius: 0.1
                },
                1.0
            ),
            Err(AnalysisError::EmptyRegion {
                argument: "region",
                ..
            })
        ));
        assert!(matches!(
            particle_stress(&pos, &[0.5, 0.0], &c, 1.0),
            Err(AnalysisError::NonPositive {
                argument: "radii",
                index: 1,
                ..
            })
        ));
        assert!(matches!(
            love_weber_stress(&pos, &c, &Region::All { area }, -1.0),
            Err(AnalysisError::InvalidParameter {
                argument: "thickness",
                ..
            })
        ));
    }
}
