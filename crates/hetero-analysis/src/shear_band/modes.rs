//! Deformation mode of a snapshot (single band, crossing bands, diffuse bulging) from the band mask's connected parts.

use std::f64::consts::PI;

use super::band::principal_axis;
use crate::error::{AnalysisError, Result};
use crate::neighbors::grid::Grid;
use crate::validate;

/// The deformation mode of a snapshot.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DeformationMode {
    /// One dominant band orientation.
    SingleBand,
    /// Two or more band orientations (an X or several bands at different angles).
    CrossingBands,
    /// No localisation: the band particles are scattered or form no oriented structure.
    DiffuseBulging,
}

/// Parameters of the mode classification. Lengths are in mean particle diameters `d`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeParams {
    /// Band particles closer than this are connected [d]. Default 2.5: inside a band the
    /// band particles nearly touch (spacing ~1 d) even where the mask has gaps, while the
    /// ~2 % of scattered particles above the threshold in a diffuse field lie ~7 d apart.
    pub link_distance: f64,
    /// A part counts when it holds at least this many particles. Default 10: a band
    /// segment a few diameters long and wide already holds more, while chance clusters of
    /// above-threshold particles in a noisy field rarely reach it.
    pub min_part_particles: usize,
    /// ... and at least this fraction of the band particles. Default 0.05: in a localised
    /// field specks much smaller than the band are noise, not another band.
    pub min_part_fraction: f64,
    /// The field is diffuse when the counted parts hold less than this fraction of the
    /// band particles. Default 0.5: a band gathers most of the mask into long parts, while
    /// the mask of a noisy uniform field stays mostly in specks.
    pub min_connected_fraction: f64,
    /// Radius of the neighbourhood (same part) whose principal axis gives a particle's
    /// local band orientation [d]. Default 5: several diameters along a band of a few
    /// diameters' thickness.
    pub local_radius: f64,
    /// A local neighbourhood is oriented when its variance ratio major/minor is at least
    /// this. Default 4 (an aspect ratio of 2): a disk-shaped (crossing or blob)
    /// neighbourhood gives ~1.
    pub min_anisotropy: f64,
    /// The field is diffuse when fewer than this fraction of the counted parts' particles
    /// are oriented. Default 0.3: along a band most neighbourhoods are elongated (only the
    /// ends and a crossing are not), while blobs give almost none.
    pub min_oriented_fraction: f64,
    /// A dominant orientation holds at least this fraction of the oriented particles
    /// (within +-15 degrees of its peak bin's centre). Default 0.2: each of two crossing
    /// bands holds about half, so 0.2 tolerates one band being much shorter, while the
    /// scatter of a single band's local axes spreads over few bins.
    pub min_orientation_fraction: f64,
    /// Dominant orientations closer than this are one [degrees]. Default 30: conjugate
    /// bands of a biaxial test are 60–90 degrees apart, the scatter of one band's local
    /// axes is ~10 degrees.
    pub min_separation_deg: f64,
    /// Orientations within this angle of the x or y axis are not shear bands [degrees, in
    /// `[0, 45)`]: they are strips along the walls of a box specimen (the flanks of a
    /// bulge), whereas Mohr–Coulomb bands lie 45 +- phi/2 degrees from the axes, i.e. 25–35
    /// degrees away for phi = 20–40 degrees. Default 10; 0 keeps every orientation (for
    /// specimens whose walls are not along the axes).
    pub axis_exclusion_deg: f64,
}

impl Default for ModeParams {
    fn default() -> Self {
        Self {
            link_distance: 2.5,
            min_part_particles: 10,
            min_part_fraction: 0.05,
            min_connected_fraction: 0.5,
            local_radius: 5.0,
            min_anisotropy: 4.0,
            min_oriented_fraction: 0.3,
            min_orientation_fraction: 0.2,
            min_separation_deg: 30.0,
            axis_exclusion_deg: 10.0,
        }
    }
}

impl ModeParams {
    /// Checks every field ([`classify_deformation`] calls it): `link_distance`,
    /// `local_radius`, `min_anisotropy` and `min_separation_deg` finite and `> 0`; the
    /// four fractions (`min_part_fraction`, `min_connected_fraction`,
    /// `min_oriented_fraction`, `min_orientation_fraction`) in `[0, 1]`;
    /// `axis_exclusion_deg` in `[0, 45)`. Any `min_part_particles` is valid (a part
    /// holds at least one particle, so 0 and 1 both keep every part). The error names
    /// the field at fault.
    pub fn validate(&self) -> Result<()> {
        for (name, v) in [
            ("link_distance", self.link_distance),
            ("local_radius", self.local_radius),
            ("min_anisotropy", self.min_anisotropy),
            ("min_separation_deg", self.min_separation_deg),
        ] {
            validate::positive_scalar(name, v)?;
        }
        for (argument, f) in [
            ("min_part_fraction", self.min_part_fraction),
            ("min_connected_fraction", self.min_connected_fraction),
            ("min_oriented_fraction", self.min_oriented_fraction),
            ("min_orientation_fraction", self.min_orientation_fraction),
        ] {
            if !(0.0..=1.0).contains(&f) {
                return Err(AnalysisError::InvalidParameter {
                    argument,
                    reason: format!("{f} must lie in [0, 1]"),
                });
            }
        }
        if !(self.axis_exclusion_deg >= 0.0 && self.axis_exclusion_deg < 45.0) {
            return Err(AnalysisError::InvalidParameter {
                argument: "axis_exclusion_deg",
                reason: format!("{} must lie in [0, 45)", self.axis_exclusion_deg),
            });
        }
        Ok(())
    }
}

/// A connected part of the band mask.
#[derive(Debug, Clone, PartialEq)]
pub struct BandPart {
    /// Particle ids, ascending.
    pub particles: Vec<usize>,
    /// Centroid [m].
    pub centroid: [f64; 2],
    /// Principal-axis angle from +x [rad], `[0, pi)`.
    pub orientation: f64,
    /// `sqrt(major/minor variance)`: 1 for a round blob, large for a thin band.
    pub elongation: f64,
    /// Counted (large enough) for the classification.
    pub counted: bool,
}

/// The connected parts of a band mask and the mode they imply.
#[derive(Debug, Clone, PartialEq)]
pub struct ModeReport {
    /// The mode.
    pub mode: DeformationMode,
    /// Parts ordered by their smallest particle id.
    pub parts: Vec<BandPart>,
    /// Part of each particle (`None` outside the band).
    pub part_of: Vec<Option<usize>>,
    /// Dominant band orientations [rad, `[0, pi)`], strongest first, axis-parallel ones
    /// left out.
    pub orientations: Vec<f64>,
    /// The band orientation each particle was given in step 2 [rad, `[0, pi)`]: its
    /// elongated part's axis, or its neighbourhood's; `None` outside the counted parts
    /// and where the neighbourhood is not oriented.
    pub local_orientation: Vec<Option<f64>>,
}

fn find(parent: &mut [usize], mut x: usize) -> usize {
    while parent[x] != x {
        parent[x] = parent[parent[x]];
        x = parent[x];
    }
    x
}

/// Classify the deformation mode of one snapshot from its band `mask` (see [`ModeParams`]
/// for the steps' thresholds):
/// 1. connect band particles closer than `link_distance`; count the large parts; if they
///    hold too few of the band particles the field is diffuse;
/// 2. give each particle of a counted part an orientation: the principal axis of its
///    part's particles within `local_radius`, when that neighbourhood is anisotropic
///    (a band, the arms of an X); else the part's own axis when the part is elongated
///    (variance ratio at least `min_anisotropy`: a band wide against a small
///    specimen, whose neighbourhoods are as wide as they are long);
/// 3. histogram those local axes (10-degree bins over 180 degrees, circular) and count the
///    dominant orientations, leaving out those along the x and y axes (strips along the
///    walls): one is a single band, two or more are crossing bands, none is diffuse
///    bulging.
pub fn classify_deformation(
    positions: &[[f64; 2]],
    radii: &[f64],
    mask: &[bool],
    params: &ModeParams,
) -> Result<ModeReport> {
    let n = positions.len();
    validate::finite_points("positions", positions)?;
    validate::same_len("radii", radii.len(), "positions", n)?;
    validate::positive_values("radii", radii)?;
    validate::same_len("mask", mask.len(), "positions", n)?;
    params.validate()?;
    if n == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "positions",
            what: "particle",
        });
    }
    let d = 2.0 * radii.iter().sum::<f64>() / n as f64;
    let band: Vec<usize> = (0..n).filter(|&i| mask[i]).collect();
    let bpos: Vec<[f64; 2]> = band.iter().map(|&i| positions[i]).collect();
    let nb = band.len();

    // 1. Connected parts (union–find over the band particles, sequential).
    let link = params.link_distance * d;
    let grid = Grid::with_cell(&bpos, link);
    let mut parent: Vec<usize> = (0..nb).collect();
    for (a, &xa) in bpos.iter().enumerate() {
        grid.for_each_within(xa, link, |b, _| {
            if b > a {
                let (ra, rb) = (find(&mut parent, a), find(&mut parent, b));
                if ra != rb {
                    parent[ra.max(rb)] = ra.min(rb);
                }
            }
        });
    }
    let mut label = vec![usize::MAX; nb];
    let mut members: Vec<Vec<usize>> = Vec::new();
    for a in 0..nb {
        let r = find(&mut parent, a);
        if label[r] == usize::MAX {
            label[r] = members.len();
            members.push(Vec::new());
        }
        members[label[r]].push(a);
    }
    let min_size = params
        .min_part_particles
        .max((params.min_part_fraction * nb as f64).ceil() as usize)
        .max(3);
    let mut part_of = vec![None; n];
    let mut part_local = vec![usize::MAX; nb];
    let mut parts = Vec::with_capacity(members.len());
    let mut counted_particles = 0;
    for (k, m) in members.iter().enumerate() {
        let pts: Vec<[f64; 2]> = m.iter().map(|&a| bpos[a]).collect();
        let (centroid, orientation, major, minor) =
            principal_axis(&pts).unwrap_or((pts[0], 0.0, 0.0, 0.0));
        let counted = m.len() >= min_size;
        if counted {
            counted_particles += m.len();
        }
        for &a in m {
            part_of[band[a]] = Some(k);
            part_local[a] = k;
        }
        parts.push(BandPart {
            particles: m.iter().map(|&a| band[a]).collect(),
            centroid,
            orientation,
            elongation: if minor > 0.0 {
                (major / minor).sqrt()
            } else {
                f64::INFINITY
            },
            counted,
        });
    }
    let mut local_orientation = vec![None; n];
    let diffuse = |parts, part_of, local_orientation| ModeReport {
        mode: DeformationMode::DiffuseBulging,
        parts,
        part_of,
        orientations: vec![],
        local_orientation,
    };
    if nb < min_size || (counted_particles as f64) < params.min_connected_fraction * nb as f64 {
        return Ok(diffuse(parts, part_of, local_orientation));
    }

    // 2. Local orientations.
    let local = params.local_radius * d;
    let lgrid = Grid::with_cell(&bpos, local);
    let mut angles = Vec::new();
    let mut scratch = Vec::new();
    for (a, &xa) in bpos.iter().enumerate() {
        let part = &parts[part_local[a]];
        if !part.counted {
            continue;
        }
        scratch.clear();
        lgrid.for_each_within(xa, local, |b, _| {
            if part_local[b] == part_local[a] {
                scratch.push(bpos[b]);
            }
        });
        let own = (scratch.len() >= 5)
            .then(|| principal_axis(&scratch))
            .flatten()
            .filter(|&(_, _, major, minor)| major >= params.min_anisotropy * minor && major > 0.0)
            .map(|(_, ang, _, _)| ang);
        // The neighbourhood's axis first (the arms of an X keep theirs); the part's
        // only where the neighbourhood is not oriented but the part is (a band wide
        // against a small specimen, whose neighbourhoods are as wide as long).
        let elongated = part.elongation * part.elongation >= params.min_anisotropy;
        if let Some(ang) = own.or(elongated.then_some(part.orientation)) {
            angles.push(ang);
            local_orientation[band[a]] = Some(ang);
        }
    }
    if (angles.len() as f64) < params.min_oriented_fraction * counted_particles as f64 {
        return Ok(diffuse(parts, part_of, local_orientation));
    }

    // 3. Dominant orientations on a circular 18-bin histogram.
    const BINS: usize = 18;
    let mut hist = [0usize; BINS];
    for &a in &angles {
        hist[((a / PI * BINS as f64) as usize).min(BINS - 1)] += 1;
    }
    let window = |b: usize| hist[(b + BINS - 1) % BINS] + hist[b] + hist[(b + 1) % BINS];
    let mut peaks: Vec<(usize, usize)> = (0..BINS)
        .filter(|&b| {
            let (l, r) = (hist[(b + BINS - 1) % BINS], hist[(b + 1) % BINS]);
            hist[b] > 0 && hist[b] >= l && hist[b] >= r
        })
        .map(|b| (window(b), b))
        .filter(|&(w, _)| w as f64 >= params.min_orientation_fraction * angles.len() as f64)
        .collect();
    peaks.sort_by(|x, y| y.0.cmp(&x.0).then(x.1.cmp(&y.1)));
    let sep = params.min_separation_deg.to_radians();
    let mut orientations: Vec<f64> = Vec::new();
    for (_, b) in peaks {
        // Refine to the doubled-angle circular mean of the local axes within the window.
        let centre = (b as f64 + 0.5) * PI / BINS as f64;
        let (mut c, mut s) = (0.0, 0.0);
        for &a in &angles {
            let diff = (a - centre).rem_euclid(PI);
            if diff.min(PI - diff) <= 1.5 * PI / BINS as f64 {
                c += (2.0 * a).cos();
                s += (2.0 * a).sin();
            }
        }
        let ang = (0.5 * s.atan2(c)).rem_euclid(PI);
        let far = orientations.iter().all(|&o| {
            let diff = (ang - o).rem_euclid(PI);
            diff.min(PI - diff) >= sep
        });
        if far {
            orientations.push(ang);
        }
    }
    let excl = params.axis_exclusion_deg.to_radians();
    orientations.retain(|&o| {
        let to_axis = (o.rem_euclid(PI / 2.0)).min(PI / 2.0 - o.rem_euclid(PI / 2.0));
        to_axis >= excl
    });
    let mode = match orientations.len() {
        0 => DeformationMode::DiffuseBulging,
        1 => DeformationMode::SingleBand,
        _ => DeformationMode::CrossingBands,
    };
    Ok(ModeReport {
        mode,
        parts,
        part_of,
        orientations,
        local_orientation,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_validate_names_each_bad_field() {
        let d = ModeParams::default();
        assert_eq!(d.validate(), Ok(()));
        let argument = |p: ModeParams| match p.validate() {
            Err(e) => e.argument(),
            Ok(()) => panic!("{p:?} accepted"),
        };
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let cases = [
                (
                    ModeParams {
                        link_distance: bad,
                        ..d
                    },
                    "link_distance",
                ),
                (
                    ModeParams {
                        local_radius: bad,
                        ..d
                    },
                    "local_radius",
                ),
                (
                    ModeParams {
                        min_anisotropy: bad,
                        ..d
                    },
                    "min_anisotropy",
                ),
                (
                    ModeParams {
                        min_separation_deg: bad,
                        ..d
                    },
                    "min_separation_deg",
                ),
            ];
            for (p, name) in cases {
                assert_eq!(argument(p), name);
            }
        }
        for bad in [-0.1, 1.5, f64::NAN] {
            let cases = [
                (
                    ModeParams {
                        min_part_fraction: bad,
                        ..d
                    },
                    "min_part_fraction",
                ),
                (
                    ModeParams {
                        min_connected_fraction: bad,
                        ..d
                    },
                    "min_connected_fraction",
                ),
                (
                    ModeParams {
                        min_oriented_fraction: bad,
                        ..d
                    },
                    "min_oriented_fraction",
                ),
                (
                    ModeParams {
                        min_orientation_fraction: bad,
                        ..d
                    },
                    "min_orientation_fraction",
                ),
            ];
            for (p, name) in cases {
                assert_eq!(argument(p), name);
            }
        }
        for axis_exclusion_deg in [-1.0, 45.0, f64::NAN] {
            let p = ModeParams {
                axis_exclusion_deg,
                ..d
            };
            assert_eq!(argument(p), "axis_exclusion_deg");
        }
        let keep_all = ModeParams {
            axis_exclusion_deg: 0.0,
            ..d
        };
        assert_eq!(keep_all.validate(), Ok(()));
    }
}
