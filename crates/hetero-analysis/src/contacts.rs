//! Contact lists as plain arrays (particle–particle and particle–wall), their periodic box, and their per-particle incidence.

use crate::error::{AnalysisError, Result};
use crate::periodic::PeriodicBox;
use crate::validate;

/// The contacts of a snapshot, borrowed from plain arrays.
///
/// Sign convention: `forces[c]` is the force [N] exerted **on particle `pairs[c][0]`** by
/// `pairs[c][1]` at `points[c]` [m]; the other particle receives the opposite force.
/// `wall_forces[w]` is the force on particle `wall_particles[w]` from a wall at
/// `wall_points[w]`. A compressive contact therefore pushes `i` away from `j`.
///
/// Periodic sides: a contact across a side joins `i` to an image of `j`, and its point lies
/// near one image or the other. Give the box with [`Contacts::with_periodic`] and every
/// contact-based analysis takes its branch vectors — centre to contact point, centre to
/// centre, lever arms — as minimum images ([`PeriodicBox::minimum_image`]), so it does not
/// matter which image of a particle or of the point the arrays hold; region membership
/// wraps too. Without a periodic axis nothing changes, bit for bit.
#[derive(Debug, Clone, Copy, Default)]
pub struct Contacts<'a> {
    /// `[i, j]` particle indices of each particle–particle contact.
    pub pairs: &'a [[usize; 2]],
    /// Contact point of each pair [m].
    pub points: &'a [[f64; 2]],
    /// Force on `i` from `j` [N].
    pub forces: &'a [[f64; 2]],
    /// Particle of each wall contact.
    pub wall_particles: &'a [usize],
    /// Contact point of each wall contact [m].
    pub wall_points: &'a [[f64; 2]],
    /// Force on the particle from the wall [N].
    pub wall_forces: &'a [[f64; 2]],
    /// The periodic sides the contacts may cross (default: none).
    pub periodic: PeriodicBox,
}

impl<'a> Contacts<'a> {
    /// Particle–particle contacts only.
    pub fn new(pairs: &'a [[usize; 2]], points: &'a [[f64; 2]], forces: &'a [[f64; 2]]) -> Self {
        Self {
            pairs,
            points,
            forces,
            ..Default::default()
        }
    }

    /// The same contacts plus wall contacts.
    pub fn with_walls(
        self,
        wall_particles: &'a [usize],
        wall_points: &'a [[f64; 2]],
        wall_forces: &'a [[f64; 2]],
    ) -> Self {
        Self {
            wall_particles,
            wall_points,
            wall_forces,
            ..self
        }
    }

    /// The same contacts in a periodic box: branch vectors become minimum images.
    pub fn with_periodic(self, periodic: PeriodicBox) -> Self {
        Self { periodic, ..self }
    }

    /// The vector from `from` to `to` [m]: the minimum image in the periodic box, the plain
    /// difference (same bits) without one.
    #[inline]
    pub(crate) fn arm(&self, from: [f64; 2], to: [f64; 2]) -> [f64; 2] {
        self.periodic.delta(from, to)
    }

    /// Check lengths, indices `< n_particles`, no self-contact, finite points and forces,
    /// a valid periodic box.
    pub fn validate(&self, n_particles: usize) -> Result<()> {
        self.periodic.validate()?;
        let m = self.pairs.len();
        validate::same_len("points", self.points.len(), "pairs", m)?;
        validate::same_len("forces", self.forces.len(), "pairs", m)?;
        for (c, &[i, j]) in self.pairs.iter().enumerate() {
            for v in [i, j] {
                if v >= n_particles {
                    return Err(AnalysisError::IndexOutOfRange {
                        argument: "pairs",
                        index: c,
                        value: v,
                        len: n_particles,
                    });
                }
            }
            if i == j {
                return Err(AnalysisError::InvalidParameter {
                    argument: "pairs",
                    reason: format!("contact {c} joins particle {i} to itself"),
                });
            }
        }
        validate::finite_points("points", self.points)?;
        validate::finite_points("forces", self.forces)?;
        let w = self.wall_particles.len();
        validate::same_len("wall_points", self.wall_points.len(), "wall_particles", w)?;
        validate::same_len("wall_forces", self.wall_forces.len(), "wall_particles", w)?;
        validate::indices_below("wall_particles", self.wall_particles, n_particles)?;
        validate::finite_points("wall_points", self.wall_points)?;
        validate::finite_points("wall_forces", self.wall_forces)?;
        Ok(())
    }
}

/// One contact as seen from one particle: the contact point, the force on this particle,
/// and the other particle (`None` for a wall).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Incidence {
    pub point: [f64; 2],
    pub force: [f64; 2],
    pub other: Option<usize>,
}

/// Per-particle lists of incidences in a fixed order: pair contacts by ascending contact
/// index, then wall contacts by ascending index. Built sequentially.
pub(crate) struct Incidences {
    offsets: Vec<usize>,
    items: Vec<Incidence>,
    /// The contacts' periodic box.
    pub periodic: PeriodicBox,
}

impl Incidences {
    /// Assumes `contacts.validate(n)` passed.
    pub(crate) fn new(n: usize, contacts: &Contacts<'_>) -> Self {
        let mut offsets = vec![0usize; n + 1];
        for &[i, j] in contacts.pairs {
            offsets[i + 1] += 1;
            offsets[j + 1] += 1;
        }
        for &p in contacts.wall_particles {
            offsets[p + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let blank = Incidence {
            point: [0.0; 2],
            force: [0.0; 2],
            other: None,
        };
        let mut items = vec![blank; offsets[n]];
        for (c, &[i, j]) in contacts.pairs.iter().enumerate() {
            let (pt, f) = (contacts.points[c], contacts.forces[c]);
            items[fill[i]] = Incidence {
                point: pt,
                force: f,
                other: Some(j),
            };
            fill[i] += 1;
            items[fill[j]] = Incidence {
                point: pt,
                force: [-f[0], -f[1]],
                other: Some(i),
            };
            fill[j] += 1;
        }
        for (w, &p) in contacts.wall_particles.iter().enumerate() {
            items[fill[p]] = Incidence {
                point: contacts.wall_points[w],
                force: contacts.wall_forces[w],
                other: None,
            };
            fill[p] += 1;
        }
        Self {
            offsets,
            items,
            periodic: contacts.periodic,
        }
    }

    /// Arm from a particle's centre `x` to the point of its contact `c` [m] (minimum image).
    #[inline]
    pub(crate) fn arm(&self, x: [f64; 2], c: &Incidence) -> [f64; 2] {
        self.periodic.delta(x, c.point)
    }

    pub(crate) fn of(&self, p: usize) -> &[Incidence] {
        &self.items[self.offsets[p]..self.offsets[p + 1]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validate_names_arguments() {
        let pairs = [[0, 1], [1, 2]];
        let pts = [[0.0; 2]; 2];
        let f = [[0.0; 2]; 2];
        assert!(Contacts::new(&pairs, &pts, &f).validate(3).is_ok());
        assert!(matches!(
            Contacts::new(&pairs, &pts, &f).validate(2),
            Err(AnalysisError::IndexOutOfRange {
                argument: "pairs",
                index: 1,
                value: 2,
                len: 2
            })
        ));
        assert!(matches!(
            Contacts::new(&pairs, &pts[..1], &f).validate(3),
            Err(AnalysisError::LengthMismatch {
                argument: "points",
                found: 1,
                expected: 2,
                ..
            })
        ));
        let bad = [[0.0, f64::NAN], [0.0; 2]];
        assert!(matches!(
            Contacts::new(&pairs, &pts, &bad).validate(3),
            Err(AnalysisError::NonFinite {
                argument: "forces",
                index: 0
            })
        ));
        let c = Contacts::new(&pairs, &pts, &f).with_walls(&[5], &[[0.0; 2]], &[[0.0; 2]]);
        assert!(matches!(
            c.validate(3),
            Err(AnalysisError::IndexOutOfRange {
                argument: "wall_particles",
                index: 0,
                ..
            })
        ));
    }

    #[test]
    fn incidence_order_and_newton_third_law() {
        let pairs = [[0, 1], [2, 0]];
        let pts = [[0.5, 0.0], [-0.5, 0.0]];
        let f = [[1.0, 2.0], [3.0, 4.0]];
        let c = Contacts::new(&pairs, &pts, &f).with_walls(&[0], &[[0.0, 1.0]], &[[0.0, -5.0]]);
        let inc = Incidences::new(3, &c);
        let of0 = inc.of(0);
        assert_eq!(of0.len(), 3);
        assert_eq!(of0[0].force, [1.0, 2.0]);
        assert_eq!(of0[1].force, [-3.0, -4.0]);
        assert_eq!(of0[2].other, None);
        assert_eq!(inc.of(1)[0].force, [-1.0, -2.0]);
    }
}
