//! The contact fabric tensor of Satake and Oda and its anisotropy (Rothenburg and
//! Bathurst 1989): the standard measures of how contact normals are oriented, beside
//! the paper's heterogeneous degrees.

use crate::contacts::Contacts;
use crate::error::{AnalysisError, Result};
use crate::geometry::{Mat2, principal_stress};
use crate::validate;

/// The fabric of a set of disk–disk contacts.
#[derive(Debug, Clone, PartialEq)]
pub struct Fabric {
    /// `F = (1/N_c) sum_c n_c (x) n_c` (or weighted by the normal force, see
    /// [`fabric`]); trace 1.
    pub tensor: Mat2,
    /// Anisotropy `a = 2 (F_1 - F_2)` of the distribution
    /// `E(theta) = (1 + a cos 2 (theta - theta_a)) / (2 pi)` whose second moment is
    /// `F`: 0 for isotropic normals, 2 when all are parallel.
    pub anisotropy: f64,
    /// Direction `theta_a` of the major principal value, degrees in [0, 180).
    pub direction_deg: f64,
    /// Contact-normal angle of each contact, degrees in [0, 180) (a normal and its
    /// opposite are one direction).
    pub angles_deg: Vec<f64>,
    /// Contacts counted.
    pub n_contacts: usize,
}

/// The fabric tensor of the disk–disk `contacts` of the particles at `positions` [m]:
/// the normals are the unit branch vectors centre to centre (minimum images in a
/// periodic box); with `force_weighted`, each contact weighs by its normal force
/// magnitude `|f . n|` (the force-weighted fabric), else equally. Wall contacts are not
/// counted.
///
/// Errors: invalid contacts, coincident centres of a contact, no contact (or, weighted,
/// no normal force).
pub fn fabric(
    positions: &[[f64; 2]],
    contacts: &Contacts<'_>,
    force_weighted: bool,
) -> Result<Fabric> {
    validate::finite_points("positions", positions)?;
    contacts.validate(positions.len())?;
    let (mut f, mut total) = ([[0.0f64; 2]; 2], 0.0f64);
    let mut angles = Vec::with_capacity(contacts.pairs.len());
    for (c, &[i, j]) in contacts.pairs.iter().enumerate() {
        let d = contacts.arm(positions[i], positions[j]);
        let len = d[0].hypot(d[1]);
        if len == 0.0 {
            return Err(AnalysisError::DuplicatePoint {
                argument: "positions",
                first: i.min(j),
                second: i.max(j),
            });
        }
        let n = [d[0] / len, d[1] / len];
        let w = if force_weighted {
            let fc = contacts.forces[c];
            (fc[0] * n[0] + fc[1] * n[1]).abs()
        } else {
            1.0
        };
        for a in 0..2 {
            for b in 0..2 {
                f[a][b] += w * n[a] * n[b];
            }
        }
        total += w;
        angles.push(n[1].atan2(n[0]).to_degrees().rem_euclid(180.0));
    }
    // A sum of finite non-negative weights: zero, not NaN, when nothing counts.
    if total <= 0.0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "contacts",
            what: if force_weighted {
                "contact with a normal force"
            } else {
                "disk-disk contact"
            },
        });
    }
    for row in &mut f {
        for v in row.iter_mut() {
            *v /= total;
        }
    }
    // The principal values of a symmetric tensor: principal_stress reads a
    // tension-positive tensor, so the negated fabric gives F_1 >= F_2 with F_1's angle.
    let p = principal_stress([[-f[0][0], -f[0][1]], [-f[1][0], -f[1][1]]]);
    Ok(Fabric {
        tensor: f,
        anisotropy: 2.0 * (p.sigma1 - p.sigma3),
        direction_deg: p.angle1.to_degrees().rem_euclid(180.0),
        angles_deg: angles,
        n_contacts: contacts.pairs.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_normals_have_the_largest_anisotropy_along_them() {
        let p = [[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]];
        let pairs = [[0, 1], [1, 2]];
        let z = [[0.0; 2]; 2];
        let f = fabric(&p, &Contacts::new(&pairs, &z, &z), false).unwrap();
        assert!((f.anisotropy - 2.0).abs() < 1e-12, "{}", f.anisotropy);
        assert!((f.direction_deg - 45.0).abs() < 1e-9, "{}", f.direction_deg);
        assert!((f.tensor[0][0] + f.tensor[1][1] - 1.0).abs() < 1e-15);
        assert_eq!(f.angles_deg.len(), 2);
        assert!((f.angles_deg[0] - 45.0).abs() < 1e-12);
    }

    #[test]
    fn the_six_directions_of_a_hexagonal_lattice_are_isotropic() {
        // One disk and its six neighbours at 60 degrees apart.
        let mut p = vec![[0.0, 0.0]];
        let mut pairs = Vec::new();
        for k in 0..6 {
            let t = (k as f64 * 60.0 + 10.0).to_radians();
            p.push([t.cos(), t.sin()]);
            pairs.push([0, k + 1]);
        }
        let z = vec![[0.0; 2]; 6];
        let f = fabric(&p, &Contacts::new(&pairs, &z, &z), false).unwrap();
        assert!(f.anisotropy.abs() < 1e-12, "{}", f.anisotropy);
        assert!((f.tensor[0][0] - 0.5).abs() < 1e-12 && f.tensor[0][1].abs() < 1e-12);
    }

    #[test]
    fn force_weighting_follows_the_strong_contacts() {
        // A vertical contact carrying 3 N and a horizontal one carrying 1 N.
        let p = [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]];
        let pairs = [[0, 1], [0, 2]];
        let pts = [[0.0; 2]; 2];
        let forces = [[0.0, -3.0], [-1.0, 0.0]];
        let c = Contacts::new(&pairs, &pts, &forces);
        let w = fabric(&p, &c, true).unwrap();
        // F = diag(1/4, 3/4): a = 2 (3/4 - 1/4) = 1, along 90 degrees.
        assert!((w.anisotropy - 1.0).abs() < 1e-12, "{}", w.anisotropy);
        assert!((w.direction_deg - 90.0).abs() < 1e-9);
        let u = fabric(&p, &c, false).unwrap();
        assert!(u.anisotropy.abs() < 1e-12);
        let e = fabric(&p, &Contacts::default(), false);
        assert!(matches!(
            e,
            Err(AnalysisError::EmptyRegion {
                argument: "contacts",
                ..
            })
        ));
    }
}
