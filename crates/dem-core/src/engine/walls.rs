//! The walls' part of a step: the disk–wall contact forces (stage 1, scalar: walls
//! are few), the forces, contact counts and servo stiffness the walls receive and the
//! work they do (stage 3), and their motion (stage 5).

use rayon::prelude::*;

use super::pairs::PassChunk;
use super::{CHUNK, Engine, body};
use crate::contact::normal::NormalModel;
use crate::contact::{self, Spec, StepCtx};
use crate::state::Core;

impl<S: Spec, const V: bool> Engine<S, V> {
    /// Stage 1, walls: every disk–wall contact's force, and the chunks' sums.
    pub(super) fn wall_pass(&mut self, core: &Core, ctx: &StepCtx) -> PassChunk {
        let law = core.settings.law;
        let limit = core.settings.limits.max_overlap_ratio;
        let core_ref: &Core = core;
        let walls = &core_ref.walls;
        PassChunk::fold(
            self.wslots
                .par_chunks_mut(CHUNK)
                .zip(self.wp.par_chunks(CHUNK))
                .enumerate()
                .map(|(c, (slots, wp))| {
                    let mut acc = PassChunk::default();
                    for k in 0..slots.len() {
                        let (p, w) = wp[k];
                        let wall = &walls[w as usize];
                        let a = body(core_ref, p as usize, [0.0, 0.0]);
                        let slot = &mut slots[k];
                        let (x, nw, vw) = (wall.point, wall.normal, wall.velocity);
                        let out = if ctx.track {
                            contact::wall::<S, V, true>(&law, ctx, &a, x, nw, vw, slot)
                        } else {
                            contact::wall::<S, V, false>(&law, ctx, &a, x, nw, vw, slot)
                        };
                        acc.absorb(&out, slot.fn_mag, slot.f, limit, c * CHUNK + k);
                    }
                    acc
                })
                .collect(),
        )
    }

    /// Stage 3: the forces on the walls, their contact counts and the servo's
    /// stiffness from this pass; returns the work the moving walls did on the
    /// particles over the step, J.
    pub(super) fn load_walls(&self, core: &mut Core) -> f64 {
        let (law, dt) = (core.settings.law, core.clock.dt);
        for w in core.walls.iter_mut() {
            w.force = [0.0, 0.0];
            w.contacts = 0;
            w.stiffness = 0.0;
        }
        let mut wall_work = 0.0;
        for (k, &(p, w)) in self.wp.iter().enumerate() {
            let slot = &self.wslots[k];
            if slot.fn_mag == 0.0 && slot.f == [0.0, 0.0] {
                continue;
            }
            let r = core.particles.radius[p as usize];
            let wall = &mut core.walls[w as usize];
            wall.force[0] -= slot.f[0];
            wall.force[1] -= slot.f[1];
            wall.contacts += 1;
            wall.stiffness += S::N::stiffness_at_force(law.kn, r, slot.fn_mag);
            wall_work += (slot.f[0] * wall.velocity[0] + slot.f[1] * wall.velocity[1]) * dt;
        }
        wall_work
    }
}

/// Stage 5: the walls move over the step; returns the largest squared displacement of
/// a wall since the last list rebuild.
pub(super) fn move_walls(core: &mut Core) -> f64 {
    let dt = core.clock.dt;
    let mut wall_disp2 = 0.0f64;
    for w in core.walls.iter_mut() {
        w.point[0] += w.velocity[0] * dt;
        w.point[1] += w.velocity[1] * dt;
        let d = [w.point[0] - w.ref_point[0], w.point[1] - w.ref_point[1]];
        wall_disp2 = wall_disp2.max(d[0] * d[0] + d[1] * d[1]);
    }
    wall_disp2
}
