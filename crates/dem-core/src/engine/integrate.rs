//! Stage 4 of a step: each particle's net force gathered from the pair buffer in a
//! fixed order, local damping, and the central-difference update of velocities,
//! positions and spins (parallel over fixed chunks of particles), with the terms of
//! the energy balance.

use rayon::prelude::*;

use super::{CHUNK, Engine};
use crate::contact::{PairForce, Spec, Store2, WallSlotOf};
use crate::error::{DemError, Result};
use crate::geometry::{Entry, GatherRef};
use crate::state::{Core, Particles};

/// Sums of one chunk of the integration pass.
#[derive(Default, Clone, Copy)]
pub(super) struct IntChunk {
    pub unbalanced: f64,
    pub ke_t: f64,
    pub ke_r: f64,
    pub ke_mean: f64,
    pub damping: f64,
    pub gravity_work: f64,
    pub max_disp2: f64,
    pub first_bad: Option<(usize, &'static str)>,
}

#[inline(always)]
fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Net force (contacts and gravity `m g`) and contact torque (0 without rotation) on
/// particle `i` of `gather` and `inv_mass` (the whole index and array, or a chunk's
/// share of both), summed from the slots of the last pair pass in the gather index's
/// fixed order. The integration and [`ContactEngine::net_forces`] both call
/// it, so the forces a user reads are the bits that moved the particle; they are not
/// stored per particle (24 bytes per particle, and their writes each step).
#[inline(always)]
pub(super) fn net_force<S: Spec>(
    i: usize,
    gather: GatherRef<'_>,
    slots: &[PairForce<S::Q>],
    wslots: &[WallSlotOf<S>],
    inv_mass: &[f64],
    g: [f64; 2],
) -> ([f64; 2], f64) {
    let mut f = [0.0f64; 2];
    let mut t = 0.0f64;
    gather.visit(i, |e| match e {
        Entry::Wall(q) => {
            let s = &wslots[q];
            f[0] += s.f[0];
            f[1] += s.f[1];
            if S::ROTATION {
                t += s.t;
            }
        }
        Entry::Pair { k, side } => {
            let s = &slots[k];
            // The j side gets the opposite force: flipping the sign bit is exact, and
            // `a + (-b)` is `a - b` bit for bit (`visit` calls this with a constant
            // side in each of its loops, so the flip is compiled away).
            let flip = (side as u64) << 63;
            f[0] += f64::from_bits(s.f[0].to_bits() ^ flip);
            f[1] += f64::from_bits(s.f[1].to_bits() ^ flip);
            // Without rotation the torque stays 0 (a checkpoint's list torques of a
            // rotation-free scene are not read).
            if S::ROTATION {
                t += s.q.get()[side];
            }
        }
    });
    let m = 1.0 / inv_mass[i];
    f[0] += m * g[0];
    f[1] += m * g[1];
    (f, t)
}

impl IntChunk {
    /// The step's error for a particle whose position or velocity is not finite.
    pub(super) fn check(&self, core: &Core) -> Result<()> {
        if let Some((i, quantity)) = self.first_bad {
            return Err(DemError::NonFinite {
                step: core.clock.step,
                time: core.clock.time,
                particle: core.particles.id[i],
                quantity,
            });
        }
        Ok(())
    }
}

impl<S: Spec, const V: bool> Engine<S, V> {
    /// Stage 4: gather, damp and integrate every particle; returns the chunks' sums.
    pub(super) fn integrate(&self, core: &mut Core) -> IntChunk {
        let dt = core.clock.dt;
        let track = core.settings.physics.track_energy;
        let dt_avg = 0.5 * (core.clock.dt_prev + dt);
        if track && core.particles.damp_impulse.len() != core.n() {
            core.particles.damp_impulse = vec![[0.0; 3]; core.n()];
        }
        let alpha = core.settings.alpha;
        let flow = core.settings.damping_flow;
        let g = core.settings.gravity;
        let rotation = core.settings.physics.rotation;
        {
            let dt_prev = core.clock.dt_prev;
            let Particles {
                pos,
                vel,
                spin,
                angle,
                radius: _,
                inv_mass,
                inv_inertia,
                ref_pos,
                damp_impulse,
                ..
            } = &mut core.particles;
            let n_chunks = pos.len().div_ceil(CHUNK);
            // Damping impulses of the previous step, for the energy identity below;
            // kept only when the scene tracks energy.
            let impulse_chunks: Vec<&mut [[f64; 3]]> = if track {
                damp_impulse.chunks_mut(CHUNK).collect()
            } else {
                (0..n_chunks).map(|_| &mut [][..]).collect()
            };
            let (inv_mass, inv_inertia, ref_pos) = (&*inv_mass, &*inv_inertia, &*ref_pos);
            let gather = self.gather.view();
            let (slots, wslots) = (&self.slots, &self.wslots);
            let chunks: Vec<IntChunk> = (
                pos.par_chunks_mut(CHUNK),
                vel.par_chunks_mut(CHUNK),
                spin.par_chunks_mut(CHUNK),
                angle.par_chunks_mut(CHUNK),
                impulse_chunks.into_par_iter(),
            )
                .into_par_iter()
                .enumerate()
                .map(|(c, (pos, vel, spin, angle, impulse))| {
                    let mut acc = IntChunk::default();
                    // The chunk's share of the per-particle arrays, indexed by `k`,
                    // so that the compiler knows each index in bounds from the loop.
                    let (base, len) = (c * CHUNK, pos.len());
                    let (vel, spin, angle) = (&mut vel[..len], &mut spin[..len], &mut angle[..len]);
                    let gather = gather.chunk(base, len);
                    let inv_mass = &inv_mass[base..base + len];
                    let inv_inertia = &inv_inertia[base..base + len];
                    let ref_pos = &ref_pos[base..base + len];
                    for k in 0..len {
                        let i = base + k;
                        let (f, t) = net_force::<S>(k, gather, slots, wslots, inv_mass, g);
                        let im = inv_mass[k];
                        let m = 1.0 / im;
                        acc.unbalanced += (f[0] * f[0] + f[1] * f[1]).sqrt();
                        let v = vel[k];
                        // Local damping opposes the velocity relative to the mean
                        // flow when one is set (the affine field the walls impose
                        // while shearing), the absolute velocity otherwise.
                        let vd = match flow {
                            None => v,
                            Some(l) => {
                                let x = pos[k];
                                [
                                    v[0] - (l[0] + l[2] * x[0] + l[3] * x[1]),
                                    v[1] - (l[1] + l[4] * x[0] + l[5] * x[1]),
                                ]
                            }
                        };
                        let fd = [
                            -alpha * f[0].abs() * sign(vd[0]),
                            -alpha * f[1].abs() * sign(vd[1]),
                        ];
                        let vn = [
                            v[0] + (f[0] + fd[0]) * im * dt_avg,
                            v[1] + (f[1] + fd[1]) * im * dt_avg,
                        ];
                        let vs = [0.5 * (v[0] + vn[0]), 0.5 * (v[1] + vn[1])];
                        // The balance uses m v_in.v_(k+1/2) / 2, the kinetic energy
                        // whose sum with the potential leapfrog conserves exactly for
                        // linear springs; the figure reported in `StepStats` is the
                        // positive m |v_k|^2 / 2 with v_k the mean of the half steps.
                        // They differ by m |a|^2 dt^2 / 8.
                        // v_in = v_(k+1/2) - a_k dt_k is v_(k-1/2) at constant step, and
                        // the virtual v_(-1/2) of the half-kick start.
                        acc.ke_mean += 0.5 * m * (vs[0] * vs[0] + vs[1] * vs[1]);
                        // Exact discrete identity of the scheme: with the kinetic energy
                        // above, the work of a force over step k is
                        // v_in . (F_k dt_k + F_(k-1) dt_(k-1)) / 2.
                        if track {
                            let vin = [
                                vn[0] - (f[0] + fd[0]) * im * dt,
                                vn[1] - (f[1] + fd[1]) * im * dt,
                            ];
                            acc.ke_t += 0.5 * m * (vin[0] * vn[0] + vin[1] * vn[1]);
                            let prev = impulse[k];
                            let now = [fd[0] * dt, fd[1] * dt];
                            acc.damping -=
                                0.5 * (vin[0] * (now[0] + prev[0]) + vin[1] * (now[1] + prev[1]));
                            acc.gravity_work +=
                                0.5 * m * (g[0] * vin[0] + g[1] * vin[1]) * (dt + dt_prev);
                            impulse[k][0] = now[0];
                            impulse[k][1] = now[1];
                        }
                        let x = pos[k];
                        let xn = [x[0] + vn[0] * dt, x[1] + vn[1] * dt];
                        if !(xn[0].is_finite()
                            && xn[1].is_finite()
                            && vn[0].is_finite()
                            && vn[1].is_finite())
                        {
                            acc.first_bad.get_or_insert((i, "position or velocity"));
                        }
                        vel[k] = vn;
                        pos[k] = xn;
                        let r0 = ref_pos[k];
                        let d2 = (xn[0] - r0[0]).powi(2) + (xn[1] - r0[1]).powi(2);
                        acc.max_disp2 = acc.max_disp2.max(d2);
                        if rotation {
                            let w = spin[k];
                            let ii = inv_inertia[k];
                            let (wn, w_in) = if S::ROTATION {
                                let td = -alpha * t.abs() * sign(w);
                                let wn = w + (t + td) * ii * dt_avg;
                                let w_in = wn - (t + td) * ii * dt;
                                if track {
                                    let now = td * dt;
                                    acc.damping -= 0.5 * w_in * (now + impulse[k][2]);
                                    impulse[k][2] = now;
                                }
                                (wn, w_in)
                            } else {
                                (w, w)
                            };
                            let ws = 0.5 * (w + wn);
                            acc.ke_r += 0.5 / ii * w_in * wn;
                            acc.ke_mean += 0.5 / ii * ws * ws;
                            spin[k] = wn;
                            angle[k] += wn * dt;
                        }
                    }
                    acc
                })
                .collect();
            let mut t = IntChunk::default();
            for o in chunks {
                t.unbalanced += o.unbalanced;
                t.ke_t += o.ke_t;
                t.ke_r += o.ke_r;
                t.ke_mean += o.ke_mean;
                t.damping += o.damping;
                t.gravity_work += o.gravity_work;
                t.max_disp2 = t.max_disp2.max(o.max_disp2);
                t.first_bad = t.first_bad.or(o.first_bad);
            }
            t
        }
    }
}
