//! What users read of the lists: every touching contact in scene ids, and the net
//! forces of the last pass (the bits that moved the particles).

use super::integrate::net_force;
use super::{Contact, Engine, body};
use crate::contact::{Body, Spec, Store2};
use crate::error::Partner;
use crate::geometry;
use crate::state::Core;

fn partner_rank(p: Partner) -> (u8, u32) {
    match p {
        Partner::Particle(j) => (0, j),
        Partner::Wall(w) => (1, w),
    }
}

pub(super) fn key_cmp(a: (u32, Partner), b: (u32, Partner)) -> std::cmp::Ordering {
    (a.0, partner_rank(a.1)).cmp(&(b.0, partner_rank(b.1)))
}

pub(super) fn key_lt(a: (u32, Partner), b: (u32, Partner)) -> bool {
    key_cmp(a, b) == std::cmp::Ordering::Less
}

/// The normal force of a contact force `f` on i along the unit normal `n` from i to
/// its partner, compression positive: `-f . n`.
fn normal_component(f: [f64; 2], n: [f64; 2]) -> f64 {
    -(f[0] * n[0] + f[1] * n[1])
}

impl<S: Spec, const V: bool> Engine<S, V> {
    /// Pair `k`'s bodies (j at the image i touches), the unit normal from i to j and
    /// their distance at the current positions, as contacts are reported.
    fn pair_frame(&self, core: &Core, k: usize) -> (Body, Body, [f64; 2], f64) {
        let [i, j] = self.ij[k];
        let s = geometry::shift_vector(self.shift[k], core.settings.len);
        let (a, b) = (
            body(core, i as usize, [0.0, 0.0]),
            body(core, j as usize, s),
        );
        let dx = [b.x[0] - a.x[0], b.x[1] - a.x[1]];
        let d = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
        let n = if d > 0.0 {
            [dx[0] / d, dx[1] / d]
        } else {
            [1.0, 0.0]
        };
        (a, b, n, d)
    }

    /// Each pair's normal force as reported: its force's component along the normal
    /// at the current positions (0 for a pair without force).
    pub(super) fn pair_normal_forces(&self, core: &Core) -> Vec<f64> {
        (0..self.ij.len())
            .map(|k| {
                let f = self.slots[k].f;
                if f == [0.0, 0.0] {
                    return 0.0;
                }
                normal_component(f, self.pair_frame(core, k).2)
            })
            .collect()
    }

    pub(super) fn report_contacts(&self, core: &Core) -> Vec<Contact> {
        let mut out = Vec::new();
        for (k, &[i, j]) in self.ij.iter().enumerate() {
            let slot = &self.slots[k];
            // An apart pair's force is zero; a touching pair's is zero only when its
            // spring and dashpot cancel exactly, which the stored normal force did
            // not tell apart either (it was zero too).
            if slot.f == [0.0, 0.0] {
                continue;
            }
            let s = geometry::shift_vector(self.shift[k], core.settings.len);
            let (a, b, n, d) = self.pair_frame(core, k);
            let overlap = a.r + b.r - d;
            let l = a.r - 0.5 * overlap;
            // The force the last pass computed, split along the normal and the
            // tangent of the positions reported with it (the pass ran one step of
            // motion earlier, and the kernel's own split is not stored).
            let fn_mag = normal_component(slot.f, n);
            let ft = [slot.f[0] + fn_mag * n[0], slot.f[1] + fn_mag * n[1]];
            let (sx, sy) = geometry::shift_offsets(self.shift[k]);
            let c = Contact {
                i: core.particles.id[i as usize],
                j: Partner::Particle(core.particles.id[j as usize]),
                point: [a.x[0] + l * n[0], a.x[1] + l * n[1]],
                normal: n,
                overlap,
                normal_force: fn_mag,
                tangential_force: ft,
                force: slot.f,
                history: self.hist[k].get(),
                image: [sx, sy],
            };
            // Report each contact from its lower id, as scene users number them.
            let jid = core.particles.id[j as usize];
            if c.i < jid {
                out.push(c);
            } else {
                out.push(Contact {
                    i: jid,
                    j: Partner::Particle(c.i),
                    normal: [-n[0], -n[1]],
                    tangential_force: [-ft[0], -ft[1]],
                    force: [-slot.f[0], -slot.f[1]],
                    history: [-c.history[0], -c.history[1]],
                    image: [-sx, -sy],
                    point: [c.point[0] - s[0], c.point[1] - s[1]],
                    ..c
                });
            }
        }
        for (k, &(p, w)) in self.wp.iter().enumerate() {
            let slot = &self.wslots[k];
            if slot.fn_mag == 0.0 && slot.f == [0.0, 0.0] {
                continue;
            }
            let wall = &core.walls[w as usize];
            let x = core.particles.pos[p as usize];
            let r = core.particles.radius[p as usize];
            let dist =
                (x[0] - wall.point[0]) * wall.normal[0] + (x[1] - wall.point[1]) * wall.normal[1];
            let overlap = r - dist;
            let n = [-wall.normal[0], -wall.normal[1]];
            let l = r - 0.5 * overlap;
            out.push(Contact {
                i: core.particles.id[p as usize],
                j: Partner::Wall(w),
                point: [x[0] + l * n[0], x[1] + l * n[1]],
                normal: n,
                overlap,
                normal_force: slot.fn_mag,
                tangential_force: [
                    slot.f[0] + slot.fn_mag * n[0],
                    slot.f[1] + slot.fn_mag * n[1],
                ],
                force: slot.f,
                history: slot.h.get(),
                image: [0, 0],
            });
        }
        out.sort_by(|a, b| key_cmp((a.i, a.j), (b.i, b.j)).then(a.image.cmp(&b.image)));
        out
    }

    pub(super) fn gathered_forces(&self, core: &Core) -> (Vec<[f64; 2]>, Vec<f64>) {
        (0..core.n())
            .map(|i| {
                net_force::<S>(
                    i,
                    self.gather.view(),
                    &self.slots,
                    &self.wslots,
                    &core.particles.inv_mass,
                    core.settings.gravity,
                )
            })
            .unzip()
    }
}
