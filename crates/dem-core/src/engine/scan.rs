//! The time-step scan over the contact lists (the stiffest particle, from the normal
//! model), the time scale before any contact exists, and the initial overlap check.

use rayon::prelude::*;

use super::report::key_lt;
use super::{CHUNK, DtScan, Engine, body};
use crate::contact::Spec;
use crate::contact::geometry as cgeom;
use crate::contact::normal::NormalModel;
use crate::error::Partner;
use crate::geometry::{self, WALL_BIT};
use crate::scene::TimeStep;
use crate::state::Core;

impl<S: Spec, const V: bool> Engine<S, V> {
    pub(super) fn scan(&self, core: &Core) -> DtScan {
        let kn = core.settings.law.kn;
        let n = core.n();
        // Normal stiffness of a contact, from the normal model: `k_pred` at the
        // overlap its closing speed would reach (all of the pair's relative kinetic
        // energy stored in the spring), `k_act` at the current one. A pair's stiffness
        // is computed in the pair's own orientation (the same bits seen from either
        // disk) and summed per particle over the CSR entries in their fixed order.
        let predict = matches!(core.settings.time_step, TimeStep::Auto { .. });
        // `closing` is 0 when nothing is predicted: the first number is then the
        // current stiffness too, and unused.
        let stiffness = S::N::scan_stiffness;
        let len = core.settings.len;
        let (ij, shift) = (&self.ij, &self.shift);
        let stiffness_of = |k: usize| -> [f64; 2] {
            let [i, j] = ij[k];
            let s = geometry::shift_vector(shift[k], len);
            let a = body(core, i as usize, [0.0, 0.0]);
            let b = body(core, j as usize, s);
            let dx = [b.x[0] - a.x[0], b.x[1] - a.x[1]];
            let d = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
            let rstar = a.r * b.r / (a.r + b.r);
            if !predict {
                // The current stiffness needs no normal, closing speed or mass.
                return stiffness(kn, a.r + b.r - d, 0.0, rstar, 0.0);
            }
            let nrm = if d > 0.0 {
                [dx[0] / d, dx[1] / d]
            } else {
                [1.0, 0.0]
            };
            let closing = (a.v[0] - b.v[0]) * nrm[0] + (a.v[1] - b.v[1]) * nrm[1];
            let meff = 1.0 / (a.inv_m + b.inv_m);
            stiffness(kn, a.r + b.r - d, closing, rstar, meff)
        };
        // With an automatic step each pair's predicted stiffness takes a fifth root,
        // so it is computed once per pair into a buffer (16 bytes per pair, only in
        // such runs); with a fixed step the square roots are cheaper than the buffer.
        let kbuf: Vec<[f64; 2]> = if predict {
            (0..ij.len())
                .into_par_iter()
                .with_min_len(CHUNK)
                .map(stiffness_of)
                .collect()
        } else {
            Vec::new()
        };
        let kpair = |k: usize| -> [f64; 2] { if predict { kbuf[k] } else { stiffness_of(k) } };
        let kwall: Vec<[f64; 2]> = self
            .wp
            .iter()
            .map(|&(p, w)| {
                let a = body(core, p as usize, [0.0, 0.0]);
                let wall = &core.walls[w as usize];
                let dist = (a.x[0] - wall.point[0]) * wall.normal[0]
                    + (a.x[1] - wall.point[1]) * wall.normal[1];
                let closing = if predict {
                    -((a.v[0] - wall.velocity[0]) * wall.normal[0]
                        + (a.v[1] - wall.velocity[1]) * wall.normal[1])
                } else {
                    0.0
                };
                stiffness(kn, a.r - dist, closing, a.r, 1.0 / a.inv_m)
            })
            .collect();
        let (kpair, kwall) = (&kpair, &kwall);
        let chunks: Vec<(f64, usize, f64, usize, f64)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut best = (f64::INFINITY, 0usize, f64::INFINITY, 0usize, 0.0f64);
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    let m = 1.0 / core.particles.inv_mass[i];
                    let (mut k_pred, mut k_act) = (0.0f64, 0.0f64);
                    for &e in &self.entries[self.offsets[i] as usize..self.offsets[i + 1] as usize]
                    {
                        let k = if e & WALL_BIT != 0 {
                            kwall[(e & !WALL_BIT) as usize]
                        } else {
                            kpair((e >> 1) as usize)
                        };
                        k_pred += k[0];
                        k_act += k[1];
                    }
                    if predict {
                        let tp = (m / k_pred).sqrt();
                        if tp < best.0 {
                            best.0 = tp;
                            best.1 = i;
                        }
                    }
                    let tc = (2.0 * m / k_act).sqrt();
                    if tc < best.2 {
                        best.2 = tc;
                        best.3 = i;
                    }
                    let v = core.particles.vel[i];
                    best.4 = best.4.max((v[0] * v[0] + v[1] * v[1]).sqrt());
                }
                best
            })
            .collect();
        let mut predicted = (f64::INFINITY, 0);
        let mut scan = DtScan {
            predicted: None,
            critical: (f64::INFINITY, 0),
            max_speed: 0.0,
        };
        for (tp, ip, tc, ic, v) in chunks {
            if tp < predicted.0 {
                predicted = (tp, ip);
            }
            if tc < scan.critical.0 {
                scan.critical = (tc, ic);
            }
            scan.max_speed = scan.max_speed.max(v);
        }
        for w in &core.walls {
            scan.max_speed = scan.max_speed.max(w.velocity[0].hypot(w.velocity[1]));
        }
        if predict {
            scan.predicted = Some(predicted);
        }
        scan
    }

    pub(super) fn period_before_contact(
        &self,
        core: &Core,
        reference_pressure: Option<f64>,
    ) -> f64 {
        let (kn, t) = (core.settings.law.kn, core.settings.thickness);
        core.particles
            .radius
            .iter()
            .zip(&core.particles.inv_mass)
            .map(|(&r, &im)| {
                let rstar = 0.5 * r;
                let delta = match reference_pressure {
                    Some(p) => S::N::overlap_at_force(kn, rstar, p * 2.0 * r * t),
                    None => 0.01 * r,
                };
                (1.0 / S::N::stiffness_per_mass(im, kn, delta, rstar)).sqrt()
            })
            .fold(f64::INFINITY, f64::min)
    }

    pub(super) fn worst_overlap(&self, core: &Core) -> Option<(usize, Partner, f64)> {
        let limit = core.settings.limits.max_overlap_ratio;
        let mut worst: Option<(u32, Partner, f64)> = None;
        let mut consider = |i: usize, partner: Partner, ratio: f64| {
            if ratio > limit {
                let key = (core.particles.id[i], partner);
                let better = match worst {
                    None => true,
                    Some((wi, wp, _)) => key_lt(key, (wi, wp)),
                };
                if better {
                    worst = Some((core.particles.id[i], partner, ratio));
                }
            }
        };
        for (k, &[i, j]) in self.ij.iter().enumerate() {
            let ratio = self.pair_geometry(core, k).ratio;
            let (ii, jj) = if core.particles.id[i as usize] < core.particles.id[j as usize] {
                (i as usize, j as usize)
            } else {
                (j as usize, i as usize)
            };
            consider(ii, Partner::Particle(core.particles.id[jj]), ratio);
        }
        for &(p, w) in &self.wp {
            let wall = &core.walls[w as usize];
            let r = core.particles.radius[p as usize];
            let delta =
                cgeom::wall_overlap(core.particles.pos[p as usize], r, wall.point, wall.normal);
            consider(p as usize, Partner::Wall(w), delta / r);
        }
        worst.map(|(id, partner, ratio)| {
            let i = core.particles.id.iter().position(|&x| x == id).unwrap_or(0);
            (i, partner, ratio)
        })
    }
}
