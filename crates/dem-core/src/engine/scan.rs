//! The time-step scan over the contact lists (the stiffest particle, from the normal
//! model), the time scale before any contact exists, and the initial overlap check.

use rayon::prelude::*;

use super::report::key_lt;
use super::{CHUNK, DtScan, Engine, body};
use crate::contact::Spec;
use crate::contact::geometry as cgeom;
use crate::contact::normal::NormalModel;
use crate::error::Partner;
use crate::geometry::{self, Entry, GatherRef, WALL_BIT};
use crate::scene::TimeStep;
use crate::state::Core;

impl<S: Spec, const V: bool> Engine<S, V> {
    pub(super) fn scan(&self, core: &Core) -> DtScan {
        let n = core.n();
        // Normal stiffness of a contact, from the normal model: `k_pred` at the
        // overlap its closing speed would reach (all of the pair's relative kinetic
        // energy stored in the spring), `k_act` at the current one. A pair's stiffness
        // is computed in the pair's own orientation (the same bits seen from either
        // disk) and summed per particle in the gather index's fixed order.
        let predict = matches!(core.settings.time_step, TimeStep::Auto { .. });
        // With an automatic step each pair's predicted stiffness takes a fifth root,
        // so it is computed once per pair into a buffer (16 bytes per pair, only in
        // such runs); with a fixed step the square roots are cheaper than the buffer.
        // The buffer's inputs (distance, normal, closing speed, masses) are computed
        // 16 pairs at a time in vector registers, the fifth roots one by one.
        let kbuf: Vec<[f64; 2]> = if predict {
            let mut kbuf = vec![[0.0; 2]; self.ij.len()];
            kbuf.par_chunks_mut(CHUNK).enumerate().for_each(|(c, out)| {
                let pairs = c * CHUNK..c * CHUNK + out.len();
                let input = ScanInput::new(core, &self.ij[pairs.clone()], &self.shift[pairs]);
                predicted_stiffness::<S>(&input, out);
            });
            kbuf
        } else {
            Vec::new()
        };
        let input = ScanInput::new(core, &self.ij, &self.shift);
        let kwall = self.wall_stiffness(core, predict);
        let (kbuf, kwall, input) = (&kbuf, &kwall, &input);
        let g = self.gather.view();
        let chunks: Vec<(f64, usize, f64, usize, f64)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let mut best = (f64::INFINITY, 0usize, f64::INFINITY, 0usize, 0.0f64);
                let (lo, hi) = (c * CHUNK, ((c + 1) * CHUNK).min(n));
                // With a fixed step, the current stiffness sums of the chunk's
                // particles, each pair with both disks in the chunk computed once.
                let mut k_sums = [0.0f64; CHUNK];
                if !predict {
                    current_stiffness_sums::<S>(input, g, kwall, lo, hi, &mut k_sums[..hi - lo]);
                }
                for i in lo..hi {
                    let m = 1.0 / core.particles.inv_mass[i];
                    let (mut k_pred, mut k_act) = (0.0f64, k_sums[i - lo]);
                    if predict {
                        g.visit(i, |e| {
                            let k = match e {
                                Entry::Pair { k, .. } => kbuf[k],
                                Entry::Wall(q) => kwall[q],
                            };
                            k_pred += k[0];
                            k_act += k[1];
                        });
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

    /// `[k_pred, k_act]` of disk pair `k` (see [`Engine::scan`]), one pair at a time:
    /// the normal stiffness at the overlap its closing speed would reach (`predict`;
    /// otherwise the current one, the same number) and at the current overlap, in the
    /// pair's own orientation. The scan's lanes compute the same expressions; this is
    /// the reference the tests hold them to, bit for bit.
    #[cfg(test)]
    fn pair_stiffness(&self, core: &Core, k: usize, predict: bool) -> [f64; 2] {
        let kn = core.settings.law.kn;
        let stiffness = S::N::scan_stiffness;
        let [i, j] = self.ij[k];
        let s = geometry::shift_vector(self.shift[k], core.settings.len);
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
    }

    /// `[k_pred, k_act]` of every disk–wall pair, as [`Engine::pair_stiffness`].
    fn wall_stiffness(&self, core: &Core, predict: bool) -> Vec<[f64; 2]> {
        let kn = core.settings.law.kn;
        self.wp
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
                S::N::scan_stiffness(kn, a.r - dist, closing, a.r, 1.0 / a.inv_m)
            })
            .collect()
    }

    /// Every pair's `[k_pred, k_act]` from the lanes of the automatic-step scan and from
    /// the scalar [`Engine::pair_stiffness`], for the tests.
    #[cfg(test)]
    pub(super) fn predicted_stiffness_both(&self, core: &Core) -> (Vec<[f64; 2]>, Vec<[f64; 2]>) {
        let mut lanes = vec![[0.0; 2]; self.ij.len()];
        predicted_stiffness::<S>(&ScanInput::new(core, &self.ij, &self.shift), &mut lanes);
        let scalar = (0..self.ij.len())
            .map(|k| self.pair_stiffness(core, k, true))
            .collect();
        (lanes, scalar)
    }

    /// The current stiffness of every contribution to a net force, in the gather's
    /// order (`GatherRef::fill`), from the lanes of the fixed-step scan and from the
    /// scalar [`Engine::pair_stiffness`], for the tests.
    #[cfg(test)]
    pub(super) fn entry_stiffness_both(&self, core: &Core) -> (Vec<f64>, Vec<f64>) {
        let kwall = self.wall_stiffness(core, false);
        let g = self.gather.view();
        let n = core.n();
        let mut ents = vec![0u32; g.start(n)];
        assert_eq!(g.fill(0, 0, n, &mut ents), ents.len());
        let mut lanes = vec![0.0; ents.len()];
        let input = ScanInput::new(core, &self.ij, &self.shift);
        entry_stiffness::<S>(&input, &ents, &kwall, &mut lanes);
        let scalar = ents
            .iter()
            .map(|&e| {
                if e & WALL_BIT != 0 {
                    kwall[(e & !WALL_BIT) as usize][1]
                } else {
                    self.pair_stiffness(core, e as usize, false)[1]
                }
            })
            .collect();
        (lanes, scalar)
    }

    /// Every particle's current stiffness sum from the fixed-step scan's chunks and
    /// from the scalar [`Engine::pair_stiffness`] summed over its gather entries one by
    /// one, for the tests.
    #[cfg(test)]
    pub(super) fn current_stiffness_both(&self, core: &Core) -> (Vec<f64>, Vec<f64>) {
        let (n, g) = (core.n(), self.gather.view());
        let kwall = self.wall_stiffness(core, false);
        let input = ScanInput::new(core, &self.ij, &self.shift);
        let mut lanes = vec![0.0; n];
        for (c, out) in lanes.chunks_mut(CHUNK).enumerate() {
            let lo = c * CHUNK;
            current_stiffness_sums::<S>(&input, g, &kwall, lo, lo + out.len(), out);
        }
        let scalar = (0..n)
            .map(|i| {
                let mut k = 0.0;
                g.visit(i, |e| {
                    k += match e {
                        Entry::Pair { k, .. } => self.pair_stiffness(core, k, false)[1],
                        Entry::Wall(q) => kwall[q][1],
                    }
                });
                k
            })
            .collect();
        (lanes, scalar)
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

/// What the scan's lanes read, cut once per scan: the particle arrays to the particle
/// count, the pair arrays, and the nine periodic shifts as `shift_vector` gives them.
#[derive(Clone, Copy)]
struct ScanInput<'a> {
    kn: f64,
    pos: &'a [[f64; 2]],
    vel: &'a [[f64; 2]],
    radius: &'a [f64],
    inv_mass: &'a [f64],
    ij: &'a [[u32; 2]],
    shift: &'a [u8],
    shifts: [[f64; 2]; 9],
}

impl<'a> ScanInput<'a> {
    fn new(core: &'a Core, ij: &'a [[u32; 2]], shift: &'a [u8]) -> Self {
        let p = &core.particles;
        let n = p.pos.len();
        ScanInput {
            kn: core.settings.law.kn,
            pos: &p.pos[..n],
            vel: &p.vel[..n],
            radius: &p.radius[..n],
            inv_mass: &p.inv_mass[..n],
            ij,
            shift: &shift[..ij.len()],
            shifts: std::array::from_fn(|c| geometry::shift_vector(c as u8, core.settings.len)),
        }
    }

    /// Pair `k`'s particles, the first one's position (`+ 0.0`) and the second's
    /// shifted to the image the first meets, as `body` gives them to
    /// [`Engine::pair_stiffness`].
    #[inline(always)]
    fn pair(&self, k: usize) -> (usize, usize, [f64; 2], [f64; 2]) {
        let [i, j] = self.ij[k];
        let (i, j) = (i as usize, j as usize);
        let s = self.shifts[self.shift[k] as usize];
        let (xi, xj) = (self.pos[i], self.pos[j]);
        (
            i,
            j,
            [xi[0] + 0.0, xi[1] + 0.0],
            [xj[0] + s[0], xj[1] + s[1]],
        )
    }
}

/// Runs `$generic::<S>(args)` compiled for AVX-512 or AVX2 where the processor has
/// them, for the scan's lanes (as the pair pass does for its own).
///
/// `unsafe` here only calls a function compiled for instructions the processor may
/// lack, right after asking the processor whether it has them.
macro_rules! with_vector_isa {
    ($name:ident => $generic:ident ($($arg:ident: $ty:ty),*)) => {
        #[allow(unsafe_code)]
        fn $name<S: Spec>($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                fn avx512<S: Spec>($($arg: $ty),*) {
                    $generic::<S>($($arg),*)
                }
                #[target_feature(enable = "avx2")]
                fn avx2<S: Spec>($($arg: $ty),*) {
                    $generic::<S>($($arg),*)
                }
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the processor has AVX-512F, checked on the line above.
                    return unsafe { avx512::<S>($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the processor has AVX2, checked on the line above.
                    return unsafe { avx2::<S>($($arg),*) };
                }
            }
            $generic::<S>($($arg),*)
        }
    };
}

// The current normal stiffness of each entry of `ents` (a pair's index, or
// `WALL_BIT | q`, as `GatherRef::fill` writes them) into `out` (of the same length): a
// pair's in its own orientation, as `Engine::pair_stiffness` computes it without
// prediction; a wall's from `kwall`.
with_vector_isa!(entry_stiffness => entry_stiffness_generic(
    input: &ScanInput<'_>, ents: &[u32], kwall: &[[f64; 2]], out: &mut [f64]
));

// `[k_pred, k_act]` of each pair of `input` into `out`, as `Engine::pair_stiffness`
// computes them with prediction: the inputs of `scan_stiffness` in vector registers,
// 16 pairs at a time, then `scan_stiffness` itself pair by pair (Hertz's prediction
// takes a fifth root).
with_vector_isa!(predicted_stiffness => predicted_stiffness_generic(
    input: &ScanInput<'_>, out: &mut [[f64; 2]]
));

/// With a fixed step, the current normal stiffness summed over each contact of the
/// particles `lo..hi` into `out` (one per particle), in the gather's order: a
/// particle's pairs by their index, then its walls (the same bits as summing its
/// entries one by one). The stiffnesses come from [`entry_stiffness`], 16 at a time:
/// first the pairs a particle is `j` of whose `i` lies before the chunk (they lead its
/// entries), then the chunk's own pairs in list order, each computed once and added to
/// both of its disks when both are in the chunk (with every pair computed from each
/// disk's side, the scan took 6.5 % of a step on the LAMMPS scene, every tenth step);
/// a pair whose `j` lies past the chunk is added to `i` here and to `j` in its own chunk.
fn current_stiffness_sums<S: Spec>(
    input: &ScanInput<'_>,
    g: GatherRef<'_>,
    kwall: &[[f64; 2]],
    lo: usize,
    hi: usize,
    out: &mut [f64],
) {
    let mut ents = [0u32; SCAN_WINDOW];
    let mut owner = [0u32; SCAN_WINDOW];
    let mut window = [0.0f64; SCAN_WINDOW];
    out.fill(0.0);
    let (p0, p1) = (g.pairs_as_i(lo).start, g.pairs_as_i(hi - 1).end);
    let mut flush = |ents: &[u32], owner: &[u32], out: &mut [f64]| {
        let m = ents.len();
        entry_stiffness::<S>(input, ents, kwall, &mut window[..m]);
        for (&o, &k) in owner.iter().zip(&window[..m]) {
            out[o as usize] += k;
        }
    };
    let mut m = 0;
    for p in lo..hi {
        for &e in g.listed(p) {
            if e & WALL_BIT != 0 || e as usize >= p0 {
                break;
            }
            (ents[m], owner[m]) = (e, (p - lo) as u32);
            m += 1;
            if m == SCAN_WINDOW {
                flush(&ents, &owner, out);
                m = 0;
            }
        }
    }
    flush(&ents[..m], &owner[..m], out);
    for start in (p0..p1).step_by(SCAN_WINDOW) {
        let m = SCAN_WINDOW.min(p1 - start);
        for (t, e) in ents[..m].iter_mut().enumerate() {
            *e = (start + t) as u32;
        }
        entry_stiffness::<S>(input, &ents[..m], kwall, &mut window[..m]);
        for (t, &k) in window[..m].iter().enumerate() {
            let [i, j] = input.ij[start + t];
            out[i as usize - lo] += k;
            if (j as usize) < hi {
                out[j as usize - lo] += k;
            }
        }
    }
    for p in lo..hi {
        for &e in g.listed(p).iter().filter(|&&e| e & WALL_BIT != 0) {
            out[p - lo] += kwall[(e & !WALL_BIT) as usize][1];
        }
    }
}

/// Lanes per block of the scan's vector passes.
const SCAN_LANES: usize = 16;

/// Entries per call of `entry_stiffness` in the scan (2 KiB on the stack, no heap).
const SCAN_WINDOW: usize = 256;

// Each lane index reads and writes several lane arrays at once.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn entry_stiffness_generic<S: Spec>(
    input: &ScanInput<'_>,
    ents: &[u32],
    kwall: &[[f64; 2]],
    out: &mut [f64],
) {
    assert_eq!(ents.len(), out.len(), "one stiffness per entry");
    const L: usize = SCAN_LANES;
    let (mut ax, mut ay, mut bx, mut by) = ([0.0f64; L], [0.0; L], [0.0; L], [0.0; L]);
    let (mut ar, mut br) = ([1.0f64; L], [1.0f64; L]);
    let mut k = [0.0f64; L];
    for (block, out) in ents.chunks(L).zip(out.chunks_mut(L)) {
        for (l, &e) in block.iter().enumerate() {
            if e & WALL_BIT != 0 {
                // A wall's lane computes a pair of unit disks at the origin, unused.
                (ax[l], ay[l], bx[l], by[l], ar[l], br[l]) = (0.0, 0.0, 0.0, 0.0, 1.0, 1.0);
                continue;
            }
            let (i, j, xa, xb) = input.pair(e as usize);
            (ax[l], ay[l], bx[l], by[l]) = (xa[0], xa[1], xb[0], xb[1]);
            (ar[l], br[l]) = (input.radius[i], input.radius[j]);
        }
        for l in 0..L {
            let dx = [bx[l] - ax[l], by[l] - ay[l]];
            let d = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
            let rstar = ar[l] * br[l] / (ar[l] + br[l]);
            k[l] = S::N::scan_stiffness(input.kn, ar[l] + br[l] - d, 0.0, rstar, 0.0)[1];
        }
        for (l, (&e, o)) in block.iter().zip(out.iter_mut()).enumerate() {
            *o = if e & WALL_BIT != 0 {
                kwall[(e & !WALL_BIT) as usize][1]
            } else {
                k[l]
            };
        }
    }
}

// Each lane index reads and writes several lane arrays at once.
#[allow(clippy::needless_range_loop)]
#[inline(always)]
fn predicted_stiffness_generic<S: Spec>(input: &ScanInput<'_>, out: &mut [[f64; 2]]) {
    assert_eq!(input.ij.len(), out.len(), "one stiffness per pair");
    const L: usize = SCAN_LANES;
    let (mut ax, mut ay, mut bx, mut by) = ([0.0f64; L], [0.0; L], [0.0; L], [0.0; L]);
    let (mut avx, mut avy, mut bvx, mut bvy) = ([0.0f64; L], [0.0; L], [0.0; L], [0.0; L]);
    let (mut ar, mut br, mut aim, mut bim) = ([1.0f64; L], [1.0; L], [1.0; L], [1.0; L]);
    let (mut delta, mut closing, mut rstar, mut meff) = ([0.0f64; L], [0.0; L], [0.0; L], [0.0; L]);
    for (c, out) in out.chunks_mut(L).enumerate() {
        for l in 0..out.len() {
            let (i, j, xa, xb) = input.pair(c * L + l);
            (ax[l], ay[l], bx[l], by[l]) = (xa[0], xa[1], xb[0], xb[1]);
            let (vi, vj) = (input.vel[i], input.vel[j]);
            (avx[l], avy[l], bvx[l], bvy[l]) = (vi[0], vi[1], vj[0], vj[1]);
            (ar[l], br[l]) = (input.radius[i], input.radius[j]);
            (aim[l], bim[l]) = (input.inv_mass[i], input.inv_mass[j]);
        }
        for l in 0..L {
            let dx = [bx[l] - ax[l], by[l] - ay[l]];
            let d = (dx[0] * dx[0] + dx[1] * dx[1]).sqrt();
            rstar[l] = ar[l] * br[l] / (ar[l] + br[l]);
            let nrm = if d > 0.0 {
                [dx[0] / d, dx[1] / d]
            } else {
                [1.0, 0.0]
            };
            closing[l] = (avx[l] - bvx[l]) * nrm[0] + (avy[l] - bvy[l]) * nrm[1];
            meff[l] = 1.0 / (aim[l] + bim[l]);
            delta[l] = ar[l] + br[l] - d;
        }
        for (l, o) in out.iter_mut().enumerate() {
            *o = S::N::scan_stiffness(input.kn, delta[l], closing[l], rstar[l], meff[l]);
        }
    }
}
