//! The Verlet lists: the periodic wrap, the rebuild with its Morton re-sort and the
//! transfer of every contact's histories to the new list, and the lists as a
//! checkpoint holds them.

use super::{Engine, ListState};
use crate::contact::rolling::RollingModel;
use crate::contact::{PairForce, RollOf, Spec, Store1, Store2, WallSlotOf};
use crate::geometry::{self, Gather};
use crate::state::Core;

/// A pair's histories kept across a list rebuild: `(i, j, image, tangential,
/// rolling)`.
type OldPair<S> = (u32, u32, u8, [f64; 2], RollOf<S>);

impl<S: Spec, const V: bool> Engine<S, V> {
    /// Wraps positions into the periodic box; returns the image change of each
    /// particle (`x_new = x_old - delta * L`), or `None` when nothing is periodic.
    fn wrap(core: &mut Core) -> Option<Vec<[i32; 2]>> {
        if core.settings.periodic[0].is_none() && core.settings.periodic[1].is_none() {
            return None;
        }
        let mut delta = vec![[0i32; 2]; core.n()];
        for axis in 0..2 {
            let Some([lo, hi]) = core.settings.periodic[axis] else {
                continue;
            };
            let len = hi - lo;
            for (k, x) in core.particles.pos.iter_mut().enumerate() {
                if x[axis] >= lo && x[axis] < hi {
                    continue;
                }
                let mut m = ((x[axis] - lo) / len).floor();
                let mut c = x[axis] - m * len;
                if c >= hi {
                    c -= len;
                    m += 1.0;
                }
                x[axis] = c;
                delta[k][axis] = m as i32;
                core.particles.image[k][axis] += m as i32;
                core.particles.ref_pos[k][axis] -= m * len;
            }
        }
        Some(delta)
    }

    pub(super) fn rebuild_lists(&mut self, core: &mut Core) {
        let n = core.n();
        let delta = Self::wrap(core);
        // Old lists, keyed for the history transfer, in old internal indices. The
        // gather index and the pair forces go first, and the keys take exactly the
        // room they need: held beside the old lists, or grown by doubling, they
        // would set a run's peak memory.
        self.gather = Gather {
            first: Vec::new(),
            offsets: Vec::new(),
            entries: Vec::new(),
        };
        self.slots = Vec::new();
        // A pair's histories: tangential, and rolling (zero-sized without it).
        let mut old: Vec<OldPair<S>> = Vec::new();
        let mut old_w: Vec<(u32, u32, [f64; 2], RollOf<S>)> = Vec::new();
        if S::FRICTION {
            let kept = |h: [f64; 2], r: RollOf<S>| h != [0.0, 0.0] || r.get() != 0.0;
            let roll = |k: usize| self.roll[k];
            old.reserve_exact(
                (0..self.ij.len())
                    .filter(|&k| kept(self.hist[k].get(), roll(k)))
                    .count(),
            );
            old_w.reserve_exact(self.wslots.iter().filter(|s| kept(s.h.get(), s.r)).count());
            for (k, &[i, j]) in self.ij.iter().enumerate() {
                let h = self.hist[k].get();
                if !kept(h, roll(k)) {
                    continue;
                }
                let mut code = self.shift[k];
                if let Some(d) = &delta {
                    let (sx, sy) = geometry::shift_offsets(code);
                    let (di, dj) = (d[i as usize], d[j as usize]);
                    let (sx, sy) = (sx + dj[0] - di[0], sy + dj[1] - di[1]);
                    if !(-1..=1).contains(&sx) || !(-1..=1).contains(&sy) {
                        continue;
                    }
                    code = geometry::shift_code(sx, sy);
                }
                old.push((i, j, code, h, roll(k)));
            }
            for (k, &(p, w)) in self.wp.iter().enumerate() {
                let (h, r) = (self.wslots[k].h.get(), self.wslots[k].r);
                if kept(h, r) {
                    old_w.push((p, w, h, r));
                }
            }
        }
        // The wraps' image changes (8 bytes per particle) served only the keys.
        drop(delta);
        // The old lists are no longer needed (their histories are in `old`): free
        // them before the new ones are built, so a rebuild does not hold two copies
        // of the per-pair state at once (it set the peak memory of a run).
        self.ij = Vec::new();
        self.shift = Vec::new();
        self.hist = Vec::new();
        self.roll = Vec::new();
        self.wp = Vec::new();
        self.wslots = Vec::new();
        let sort_now = core.settings.neighbor.sort_interval > 0
            && core
                .clock
                .rebuilds
                .is_multiple_of(core.settings.neighbor.sort_interval as u64)
            && n > 1;
        if sort_now {
            let mean_d = 2.0 * core.particles.radius.iter().sum::<f64>() / n as f64;
            let perm = geometry::morton_order(&core.particles.pos, mean_d);
            core.particles.permute(&perm);
            let mut inv = vec![0u32; n];
            for (new, &o) in perm.iter().enumerate() {
                inv[o as usize] = new as u32;
            }
            for e in old.iter_mut() {
                let (a, b) = (inv[e.0 as usize], inv[e.1 as usize]);
                if a < b {
                    *e = (a, b, e.2, e.3, e.4);
                } else {
                    // Seen from the other disk both histories change sign.
                    let mut r = e.4;
                    r.set(-r.get());
                    *e = (b, a, geometry::negate_shift(e.2), [-e.3[0], -e.3[1]], r);
                }
            }
            for e in old_w.iter_mut() {
                e.0 = inv[e.0 as usize];
            }
            old.sort_unstable_by_key(|x| (x.0, x.1, x.2));
            old_w.sort_unstable_by_key(|x| (x.0, x.1));
        }
        let pairs = geometry::disk_pairs(
            &core.particles.pos,
            &core.particles.radius,
            core.settings.skin,
            core.settings.periodic,
        );
        let walls: Vec<([f64; 2], [f64; 2])> =
            core.walls.iter().map(|w| (w.point, w.normal)).collect();
        self.wp = geometry::wall_pairs(
            &core.particles.pos,
            &core.particles.radius,
            core.settings.skin,
            &walls,
        );
        self.ij = pairs.iter().map(|&(i, j, _)| [i, j]).collect();
        self.shift = pairs.iter().map(|&(_, _, s)| s).collect();
        drop(pairs);
        self.wslots = vec![WallSlotOf::<S>::default(); self.wp.len()];
        self.hist = vec![S::H::default(); self.ij.len()];
        self.roll = vec![RollOf::<S>::default(); self.ij.len()];
        if S::FRICTION {
            // Merge-join of two sorted key lists: histories survive the rebuild.
            let mut o = 0;
            for (k, (&[i, j], &s)) in self.ij.iter().zip(&self.shift).enumerate() {
                while o < old.len() && (old[o].0, old[o].1, old[o].2) < (i, j, s) {
                    o += 1;
                }
                if o < old.len() && (old[o].0, old[o].1, old[o].2) == (i, j, s) {
                    self.hist[k].set(old[o].3);
                    self.roll[k] = old[o].4;
                }
            }
            let mut o = 0;
            for (k, &(p, w)) in self.wp.iter().enumerate() {
                while o < old_w.len() && (old_w[o].0, old_w[o].1) < (p, w) {
                    o += 1;
                }
                if o < old_w.len() && (old_w[o].0, old_w[o].1) == (p, w) {
                    self.wslots[k].h.set(old_w[o].2);
                    self.wslots[k].r = old_w[o].3;
                }
            }
        }
        // The histories are in place: free the keys before the pair forces and the
        // gather index are allocated.
        drop(old);
        drop(old_w);
        self.slots = vec![PairForce::default(); self.ij.len()];
        self.gather = Gather::new(n, &self.ij, &self.wp);
        core.particles.ref_pos.clone_from(&core.particles.pos);
        for w in core.walls.iter_mut() {
            w.ref_point = w.point;
        }
        core.clock.rebuilds += 1;
        core.clock.needs_rebuild = false;
    }

    pub(super) fn lists(&self, core: &Core) -> ListState {
        ListState {
            pairs: self.ij.clone(),
            pair_shift: self.shift.clone(),
            pair_force: self.slots.iter().map(|s| s.f).collect(),
            pair_torque: self.slots.iter().map(|s| s.q.get()).collect(),
            pair_history: self.hist.iter().map(|h| h.get()).collect(),
            pair_normal_force: self.pair_normal_forces(core),
            pair_rolling: if S::R::ON {
                self.roll.iter().map(|r| r.get()).collect()
            } else {
                Vec::new()
            },
            wall_pairs: self.wp.iter().map(|&(p, w)| [p, w]).collect(),
            wall_force: self.wslots.iter().map(|s| s.f).collect(),
            wall_torque: self.wslots.iter().map(|s| s.t).collect(),
            wall_history: self.wslots.iter().map(|s| s.h.get()).collect(),
            wall_normal_force: self.wslots.iter().map(|s| s.fn_mag).collect(),
            wall_rolling: if S::R::ON {
                self.wslots.iter().map(|s| s.r.get()).collect()
            } else {
                Vec::new()
            },
        }
    }

    pub(super) fn restore_lists(&mut self, l: &ListState, n: usize) {
        self.ij.clone_from(&l.pairs);
        self.shift.clone_from(&l.pair_shift);
        self.slots = (0..l.pairs.len())
            .map(|k| {
                // The normal force is not state: it is the force's component
                // along the current normal, derived when read.
                let mut s = PairForce::<S::Q> {
                    f: l.pair_force[k],
                    ..Default::default()
                };
                s.q.set(l.pair_torque[k]);
                s
            })
            .collect();
        self.hist = l
            .pair_history
            .iter()
            .map(|&h| {
                let mut x = S::H::default();
                x.set(h);
                x
            })
            .collect();
        // Rolling displacements are read where the engine has them (the state's
        // lengths are checked against the physics before).
        let rolled = |v: &[f64], k: usize| {
            let mut r = RollOf::<S>::default();
            r.set(v.get(k).copied().unwrap_or(0.0));
            r
        };
        self.roll = (0..l.pairs.len())
            .map(|k| rolled(&l.pair_rolling, k))
            .collect();
        self.wp = l.wall_pairs.iter().map(|&[p, w]| (p, w)).collect();
        self.wslots = (0..l.wall_pairs.len())
            .map(|k| {
                let mut s = WallSlotOf::<S> {
                    f: l.wall_force[k],
                    t: l.wall_torque[k],
                    fn_mag: l.wall_normal_force[k],
                    r: rolled(&l.wall_rolling, k),
                    ..Default::default()
                };
                s.h.set(l.wall_history[k]);
                s
            })
            .collect();
        self.gather = Gather::new(n, &self.ij, &self.wp);
    }
}
