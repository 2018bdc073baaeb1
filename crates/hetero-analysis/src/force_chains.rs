//! Strong/weak contact networks and force chains after Peters et al. (2005) (SPEC §4).

use crate::contacts::{Contacts, Incidences};
use crate::error::{AnalysisError, Result};
use crate::geometry::{principal_stress, scale};
use crate::stress::{DEFAULT_THICKNESS, check_thickness, moment_sums};
use crate::validate;

/// Normal forces and the strong network of the particle–particle contacts.
#[derive(Debug, Clone, PartialEq)]
pub struct ContactNetwork {
    /// Normal force per pair contact [N], compression-positive: `-f . n`, with `n` the unit
    /// branch vector from `i` to `j` and `f` the force on `i`.
    pub normal_force: Vec<f64>,
    /// Mean normal force over the pair contacts [N].
    pub mean_normal_force: f64,
    /// Contact carries more than the mean normal force (the strong network); the others
    /// form the weak network.
    pub strong: Vec<bool>,
    /// Number of strong contacts.
    pub n_strong: usize,
}

/// Strong network: pair contacts whose normal force exceeds the mean (SPEC §4). The branch
/// vector is the minimum image in the contacts' periodic box.
/// Errors: invalid contacts, coincident centres of a pair, no pair contact.
pub fn strong_network(positions: &[[f64; 2]], contacts: &Contacts<'_>) -> Result<ContactNetwork> {
    validate::finite_points("positions", positions)?;
    contacts.validate(positions.len())?;
    if contacts.pairs.is_empty() {
        return Err(AnalysisError::EmptyRegion {
            argument: "pairs",
            what: "contact",
        });
    }
    let mut normal_force = Vec::with_capacity(contacts.pairs.len());
    for (c, &[i, j]) in contacts.pairs.iter().enumerate() {
        let l = contacts.arm(positions[i], positions[j]);
        let len = l[0].hypot(l[1]);
        if len == 0.0 {
            return Err(AnalysisError::DuplicatePoint {
                argument: "positions",
                first: i.min(j),
                second: i.max(j),
            });
        }
        let f = contacts.forces[c];
        normal_force.push(-(f[0] * l[0] + f[1] * l[1]) / len);
    }
    let mean = normal_force.iter().sum::<f64>() / normal_force.len() as f64;
    let strong: Vec<bool> = normal_force.iter().map(|&f| f > mean).collect();
    let n_strong = strong.iter().filter(|&&s| s).count();
    Ok(ContactNetwork {
        normal_force,
        mean_normal_force: mean,
        strong,
        n_strong,
    })
}

/// Parameters of the force-chain search.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceChainParams {
    /// Largest angle between a branch vector and the major principal direction of each
    /// particle it joins [degrees], in (0, 90). Default 45, Peters et al. (2005).
    pub max_angle_deg: f64,
    /// Shortest chain kept, in particles (>= 2). Default 3 (Peters et al.): two particles
    /// are a contact, not a chain.
    pub min_particles: usize,
    /// Out-of-plane thickness [m] for the particle stress. Default 1 m (SPEC §0). It scales
    /// every particle stress alike, so it changes no chain, only the reported stresses.
    pub thickness: f64,
}

impl Default for ForceChainParams {
    fn default() -> Self {
        Self {
            max_angle_deg: 45.0,
            min_particles: 3,
            thickness: DEFAULT_THICKNESS,
        }
    }
}

impl ForceChainParams {
    /// Checks every field ([`force_chains`] calls it): `thickness` finite and `> 0`,
    /// `max_angle_deg` in (0, 90) (at 90 every contact would qualify and the criterion
    /// says nothing), `min_particles >= 2`; the error names the field at fault.
    pub fn validate(&self) -> Result<()> {
        check_thickness(self.thickness)?;
        if !(self.max_angle_deg > 0.0 && self.max_angle_deg < 90.0) {
            return Err(AnalysisError::InvalidParameter {
                argument: "max_angle_deg",
                reason: format!("{} must lie in (0, 90)", self.max_angle_deg),
            });
        }
        if self.min_particles < 2 {
            return Err(AnalysisError::InvalidParameter {
                argument: "min_particles",
                reason: format!("{} must be >= 2", self.min_particles),
            });
        }
        Ok(())
    }
}

/// One force chain.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceChain {
    /// Particle ids in order along the chain.
    pub particles: Vec<usize>,
    /// Sum of the branch lengths between consecutive particles [m].
    pub length: f64,
    /// Angle of the end-to-end vector from +x [rad], in `[0, pi)`.
    pub orientation: f64,
}

/// The force chains of a snapshot.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceChains {
    /// Chains of at least `min_particles`, in the order they were found (seeds by
    /// decreasing major stress, ties by index).
    pub chains: Vec<ForceChain>,
    /// Chain index of each particle, if any (a particle belongs to at most one chain).
    pub chain_of: Vec<Option<usize>>,
    /// Major principal (most compressive) particle stress [Pa], compression-positive.
    pub major_stress: Vec<f64>,
    /// Its direction from +x [rad], in `[0, pi)`.
    pub major_direction: Vec<f64>,
    /// Mean of `major_stress` over all particles [Pa]: the candidate threshold.
    pub mean_major_stress: f64,
    /// Particle's major stress exceeds the mean.
    pub candidate: Vec<bool>,
    /// Fraction of all particles that lie in a chain.
    pub fraction_in_chains: f64,
}

/// Force chains after Peters et al., Phys. Rev. E 72, 041307 (2005):
///
/// 1. particle stress `sigma_p = (1/(A_p t)) sum_c r_c (x) f_c` (walls included) and its
///    most compressive principal value and direction `e_p`;
/// 2. candidates: particles whose major stress exceeds the mean over all particles;
/// 3. two candidates are linked through a pair contact whose branch vector lies within
///    `max_angle_deg` of `e` at **both** ends;
/// 4. chains grow from seeds (largest stress first) in both senses of `e_seed`; at each
///    particle the walk continues along `e` oriented with the travel direction, taking the
///    forward link best aligned with it (ties to the smaller id) — so a chain can bend by
///    less than the cone allows at each step but never turns back on itself (a hairpin
///    ends the chain);
/// 5. chains with at least `min_particles` are kept; their particles are taken.
///
/// In the contacts' periodic box every arm and branch vector is a minimum image, so a
/// chain runs on across a side; its length sums the links' minimum images and its
/// orientation is that of the sum of the links (the unwrapped end-to-end vector).
pub fn force_chains(
    positions: &[[f64; 2]],
    radii: &[f64],
    contacts: &Contacts<'_>,
    params: &ForceChainParams,
) -> Result<ForceChains> {
    let n = positions.len();
    validate::finite_points("positions", positions)?;
    validate::same_len("radii", radii.len(), "positions", n)?;
    validate::positive_values("radii", radii)?;
    contacts.validate(n)?;
    params.validate()?;
    if n == 0 {
        return Err(AnalysisError::EmptyRegion {
            argument: "positions",
            what: "particle",
        });
    }
    let inc = Incidences::new(n, contacts);
    let sums = moment_sums(positions, &inc);
    let periodic = contacts.periodic;
    let mut major_stress = Vec::with_capacity(n);
    let mut major_direction = Vec::with_capacity(n);
    let mut e = Vec::with_capacity(n);
    for (p, s) in sums.iter().enumerate() {
        let pr = principal_stress(scale(
            *s,
            1.0 / (std::f64::consts::PI * radii[p] * radii[p] * params.thickness),
        ));
        major_stress.push(pr.sigma1);
        major_direction.push(pr.angle1);
        e.push(pr.direction1());
    }
    let mean = major_stress.iter().sum::<f64>() / n as f64;
    let candidate: Vec<bool> = major_stress.iter().map(|&s| s > mean).collect();
    let cos_max = params.max_angle_deg.to_radians().cos();

    // Aligned links of each candidate: (neighbour, unit branch vector).
    let links: Vec<Vec<(usize, [f64; 2])>> = (0..n)
        .map(|p| {
            if !candidate[p] {
                return Vec::new();
            }
            let mut out: Vec<(usize, [f64; 2])> = Vec::new();
            for c in inc.of(p) {
                let Some(q) = c.other else { continue };
                if !candidate[q] || out.iter().any(|l| l.0 == q) {
                    continue;
                }
                let b = periodic.delta(positions[p], positions[q]);
                let len = b[0].hypot(b[1]);
                if len == 0.0 {
                    continue;
                }
                let b = [b[0] / len, b[1] / len];
                let at_p = (b[0] * e[p][0] + b[1] * e[p][1]).abs();
                let at_q = (b[0] * e[q][0] + b[1] * e[q][1]).abs();
                if at_p >= cos_max && at_q >= cos_max {
                    out.push((q, b));
                }
            }
            out
        })
        .collect();

    let mut seeds: Vec<usize> = (0..n).filter(|&p| candidate[p]).collect();
    seeds.sort_by(|&a, &b| major_stress[b].total_cmp(&major_stress[a]).then(a.cmp(&b)));
    let mut chain_of: Vec<Option<usize>> = vec![None; n];
    let mut stamp = vec![usize::MAX; n];
    let mut chains = Vec::new();
    for (s_idx, &seed) in seeds.iter().enumerate() {
        if chain_of[seed].is_some() {
            continue;
        }
        stamp[seed] = s_idx;
        let walk = |sense: f64, stamp: &mut Vec<usize>| -> Vec<usize> {
            let mut path = Vec::new();
            let mut cur = seed;
            let mut d = [sense * e[seed][0], sense * e[seed][1]];
            loop {
                let mut best: Option<(f64, usize, [f64; 2])> = None;
                for &(q, b) in &links[cur] {
                    if chain_of[q].is_some() || stamp[q] == s_idx {
                        continue;
                    }
                    let fwd = b[0] * d[0] + b[1] * d[1];
                    if fwd < cos_max {
                        continue;
                    }
                    if best.is_none_or(|(bf, bq, _)| fwd > bf || (fwd == bf && q < bq)) {
                        best = Some((fwd, q, b));
                    }
                }
                let Some((_, q, b)) = best else { break };
                stamp[q] = s_idx;
                path.push(q);
                let s = if b[0] * e[q][0] + b[1] * e[q][1] >= 0.0 {
                    1.0
                } else {
                    -1.0
                };
                d = [s * e[q][0], s * e[q][1]];
                cur = q;
            }
            path
        };
        let fwd = walk(1.0, &mut stamp);
        let bwd = walk(-1.0, &mut stamp);
        let mut particles: Vec<usize> = bwd.into_iter().rev().collect();
        particles.push(seed);
        particles.extend(fwd);
        if particles.len() < params.min_particles {
            continue;
        }
        let id = chains.len();
        let mut length = 0.0;
        let mut span = [0.0, 0.0];
        for w in particles.windows(2) {
            let l = periodic.delta(positions[w[0]], positions[w[1]]);
            length += l[0].hypot(l[1]);
            span = [span[0] + l[0], span[1] + l[1]];
        }
        if !periodic.is_periodic() {
            let (a, b) = (
                positions[particles[0]],
                positions[*particles.last().unwrap_or(&seed)],
            );
            span = [b[0] - a[0], b[1] - a[1]];
        }
        let mut orientation = span[1].atan2(span[0]);
        if orientation < 0.0 {
            orientation += std::f64::consts::PI;
        }
        if orientation >= std::f64::consts::PI {
            orientation -= std::f64::consts::PI;
        }
        for &p in &particles {
            chain_of[p] = Some(id);
        }
        chains.push(ForceChain {
            particles,
            length,
            orientation,
        });
    }
    let in_chains = chain_of.iter().filter(|c| c.is_some()).count();
    Ok(ForceChains {
        chains,
        chain_of,
        major_stress,
        major_direction,
        mean_major_stress: mean,
        candidate,
        fraction_in_chains: in_chains as f64 / n as f64,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_validate_names_each_bad_field() {
        let d = ForceChainParams::default();
        assert_eq!(d.validate(), Ok(()));
        let argument = |p: ForceChainParams| match p.validate() {
            Err(e) => e.argument(),
            Ok(()) => panic!("{p:?} accepted"),
        };
        for max_angle_deg in [0.0, 90.0, 120.0, -10.0, f64::NAN] {
            let p = ForceChainParams { max_angle_deg, ..d };
            assert_eq!(argument(p), "max_angle_deg");
        }
        for min_particles in [0, 1] {
            let p = ForceChainParams { min_particles, ..d };
            assert_eq!(argument(p), "min_particles");
        }
        for thickness in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(argument(ForceChainParams { thickness, ..d }), "thickness");
        }
        let edge = ForceChainParams {
            max_angle_deg: 89.9,
            min_particles: 2,
            thickness: 1e-3,
        };
        assert_eq!(edge.validate(), Ok(()));
    }
}
