//! Neighbour sets of each particle: exact k nearest, touching contacts, Delaunay edges, in open or periodic boxes.

mod delaunay;
pub(crate) mod grid;
mod knn;

pub use delaunay::{delaunay_neighbors, delaunay_neighbors_periodic};
pub use knn::{k_nearest, k_nearest_periodic};
pub(crate) use knn::{knn_map, knn_periodic};

use crate::error::{AnalysisError, Result};
use crate::validate;

/// Each particle's neighbour ids in compressed-row form: the neighbours of particle `i`
/// are `indices[offsets[i]..offsets[i + 1]]`.
///
/// Order within a row is part of the result and deterministic: by `(distance, index)` for
/// [`k_nearest`], ascending index for [`contact_neighbors`] and [`delaunay_neighbors`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Neighborhoods {
    offsets: Vec<usize>,
    indices: Vec<usize>,
}

impl Neighborhoods {
    /// Build from compressed rows, checking that `offsets` starts at 0, never decreases and
    /// ends at `indices.len()`, that every index is `< n_points`, and that no particle is
    /// its own neighbour.
    pub fn from_csr(n_points: usize, offsets: Vec<usize>, indices: Vec<usize>) -> Result<Self> {
        validate::same_len("offsets", offsets.len(), "n_points + 1", n_points + 1)?;
        if offsets[0] != 0 || offsets[n_points] != indices.len() {
            return Err(AnalysisError::InvalidParameter {
                argument: "offsets",
                reason: format!(
                    "must start at 0 and end at indices.len() = {} (found {} .. {})",
                    indices.len(),
                    offsets[0],
                    offsets[n_points]
                ),
            });
        }
        if let Some(i) = offsets.windows(2).position(|w| w[1] < w[0]) {
            return Err(AnalysisError::InvalidParameter {
                argument: "offsets",
                reason: format!("decreases at entry {}", i + 1),
            });
        }
        validate::indices_below("indices", &indices, n_points)?;
        for i in 0..n_points {
            if let Some(pos) = indices[offsets[i]..offsets[i + 1]]
                .iter()
                .position(|&j| j == i)
            {
                return Err(AnalysisError::InvalidParameter {
                    argument: "indices",
                    reason: format!(
                        "entry {} makes particle {i} its own neighbour",
                        offsets[i] + pos
                    ),
                });
            }
        }
        Ok(Self { offsets, indices })
    }

    /// Build from one list per particle (checked as in [`Neighborhoods::from_csr`]).
    pub fn from_lists(lists: &[Vec<usize>]) -> Result<Self> {
        let mut offsets = Vec::with_capacity(lists.len() + 1);
        offsets.push(0);
        let mut indices = Vec::new();
        for l in lists {
            indices.extend_from_slice(l);
            offsets.push(indices.len());
        }
        Self::from_csr(lists.len(), offsets, indices)
    }

    pub(crate) fn from_parts_unchecked(offsets: Vec<usize>, indices: Vec<usize>) -> Self {
        Self { offsets, indices }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.offsets.len() - 1
    }

    /// True when there are no particles.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Neighbour ids of particle `i`.
    pub fn of(&self, i: usize) -> &[usize] {
        &self.indices[self.offsets[i]..self.offsets[i + 1]]
    }

    /// Row offsets (length `len() + 1`).
    pub fn offsets(&self) -> &[usize] {
        &self.offsets
    }

    /// All neighbour ids, row after row.
    pub fn indices(&self) -> &[usize] {
        &self.indices
    }
}

/// Neighbours = touching contacts. `pairs[c] = [i, j]` is a contact between particles `i`
/// and `j` (`< n_particles`, `i != j`); a pair listed twice counts once. Rows are sorted
/// ascending. Particles with fewer than three contacts keep their short rows; analyses that
/// need three flag them.
pub fn contact_neighbors(n_particles: usize, pairs: &[[usize; 2]]) -> Result<Neighborhoods> {
    let mut counts = vec![0usize; n_particles + 1];
    for (c, &[i, j]) in pairs.iter().enumerate() {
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
        counts[i + 1] += 1;
        counts[j + 1] += 1;
    }
    for i in 0..n_particles {
        counts[i + 1] += counts[i];
    }
    let mut fill = counts.clone();
    let mut raw = vec![0usize; counts[n_particles]];
    for &[i, j] in pairs {
        raw[fill[i]] = j;
        fill[i] += 1;
        raw[fill[j]] = i;
        fill[j] += 1;
    }
    let mut offsets = Vec::with_capacity(n_particles + 1);
    offsets.push(0);
    let mut indices = Vec::with_capacity(raw.len());
    for i in 0..n_particles {
        let row = &mut raw[counts[i]..counts[i + 1]];
        row.sort_unstable();
        let mut last = usize::MAX;
        for &j in row.iter() {
            if j != last {
                indices.push(j);
                last = j;
            }
        }
        offsets.push(indices.len());
    }
    Ok(Neighborhoods { offsets, indices })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_rows_sorted_and_deduplicated() {
        let nb = contact_neighbors(4, &[[0, 2], [1, 0], [2, 0], [3, 0]]).unwrap();
        assert_eq!(nb.of(0), &[1, 2, 3]);
        assert_eq!(nb.of(2), &[0]);
        assert_eq!(nb.of(3), &[0]);
    }

    #[test]
    fn contact_bad_input_names_argument() {
        assert!(matches!(
            contact_neighbors(3, &[[0, 1], [1, 3]]),
            Err(AnalysisError::IndexOutOfRange {
                argument: "pairs",
                index: 1,
                value: 3,
                len: 3
            })
        ));
        assert!(matches!(
            contact_neighbors(3, &[[2, 2]]),
            Err(AnalysisError::InvalidParameter {
                argument: "pairs",
                ..
            })
        ));
    }

    #[test]
    fn csr_checks() {
        assert!(Neighborhoods::from_csr(2, vec![0, 1, 2], vec![1, 0]).is_ok());
        assert!(matches!(
            Neighborhoods::from_csr(2, vec![0, 1, 2], vec![1, 5]),
            Err(AnalysisError::IndexOutOfRange {
                argument: "indices",
                index: 1,
                ..
            })
        ));
        assert!(Neighborhoods::from_csr(2, vec![0, 1, 2], vec![0, 0]).is_err());
        assert!(Neighborhoods::from_csr(2, vec![0, 2, 1], vec![1, 0]).is_err());
        assert!(matches!(
            Neighborhoods::from_csr(2, vec![0, 2], vec![1, 0]),
            Err(AnalysisError::LengthMismatch {
                argument: "offsets",
                ..
            })
        ));
    }
}
