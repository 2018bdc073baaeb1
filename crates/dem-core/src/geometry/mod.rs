//! Broadphase: the Verlet pair list with a skin, built with a uniform grid for
//! near-monodisperse disks and parry's `Bvh` otherwise; periodic images; disk–wall
//! candidates; the per-particle gather index; Morton sorting.
//!
//! The list holds every pair closer than `r_i + r_j + skin`, each once with `i < j`
//! in the engine's internal order, sorted by `(i, j, shift)`, so that it does not
//! depend on the broadphase or the order in which it reports pairs.

use parry2d_f64::bounding_volume::Aabb;
use parry2d_f64::math::Vector;
use parry2d_f64::partitioning::{Bvh, BvhBuildStrategy, BvhWorkspace};
use rayon::prelude::*;

/// Code of "no periodic shift" in the 3x3 shift table.
pub(crate) const NO_SHIFT: u8 = 4;
/// Flag of a wall pair in a gather entry.
pub(crate) const WALL_BIT: u32 = 1 << 31;

/// Shift code for image offsets `sx, sy` in {-1, 0, 1}.
#[inline(always)]
pub(crate) fn shift_code(sx: i32, sy: i32) -> u8 {
    ((sx + 1) + 3 * (sy + 1)) as u8
}

/// The opposite shift: the image of i seen from j.
#[inline(always)]
pub(crate) fn negate_shift(code: u8) -> u8 {
    8 - code
}

/// Offsets `(sx, sy)` of a shift code.
#[inline(always)]
pub(crate) fn shift_offsets(code: u8) -> (i32, i32) {
    (code as i32 % 3 - 1, code as i32 / 3 - 1)
}

/// Translation of a shift code for periodic lengths `len` (0 on a non-periodic axis).
#[inline(always)]
pub(crate) fn shift_vector(code: u8, len: [f64; 2]) -> [f64; 2] {
    // Most pairs are not across a periodic boundary: skip the table and the
    // products (the result is the same +0.0s).
    if code == NO_SHIFT {
        return [0.0, 0.0];
    }
    let (sx, sy) = shift_offsets(code);
    [sx as f64 * len[0], sy as f64 * len[1]]
}

/// Candidate disk pairs: `(i, j, shift)` with `i < j`, sorted, each once.
pub(crate) fn disk_pairs(
    pos: &[[f64; 2]],
    radius: &[f64],
    skin: f64,
    periodic: [Option<[f64; 2]>; 2],
) -> Vec<(u32, u32, u8)> {
    disk_pairs_by(pos, radius, skin, periodic, Broadphase::Auto)
}

/// [`disk_pairs`] with a chosen broadphase; every choice gives the same list.
pub(crate) fn disk_pairs_by(
    pos: &[[f64; 2]],
    radius: &[f64],
    skin: f64,
    periodic: [Option<[f64; 2]>; 2],
    broadphase: Broadphase,
) -> Vec<(u32, u32, u8)> {
    let n = pos.len();
    if n < 2 {
        return Vec::new();
    }
    let rmax = radius.iter().cloned().fold(0.0, f64::max);
    let cut = 2.0 * rmax + skin;
    let len = [
        periodic[0].map_or(0.0, |[lo, hi]| hi - lo),
        periodic[1].map_or(0.0, |[lo, hi]| hi - lo),
    ];
    // Ghost images of particles within `cut` of a periodic side: (source, shift code).
    let mut ghosts: Vec<(u32, u8)> = Vec::new();
    if periodic[0].is_some() || periodic[1].is_some() {
        for (i, x) in pos.iter().enumerate() {
            let mut options = [[0i32; 3]; 2];
            let mut count = [1usize; 2];
            for axis in 0..2 {
                if let Some([lo, hi]) = periodic[axis] {
                    if x[axis] - lo < cut {
                        options[axis][count[axis]] = 1;
                        count[axis] += 1;
                    }
                    if hi - x[axis] < cut {
                        options[axis][count[axis]] = -1;
                        count[axis] += 1;
                    }
                }
            }
            for &sx in &options[0][..count[0]] {
                for &sy in &options[1][..count[1]] {
                    if sx != 0 || sy != 0 {
                        ghosts.push((i as u32, shift_code(sx, sy)));
                    }
                }
            }
        }
    }
    let leaf = |k: usize| -> (u32, u8, [f64; 2]) {
        if k < n {
            (k as u32, NO_SHIFT, pos[k])
        } else {
            let (i, code) = ghosts[k - n];
            let s = shift_vector(code, len);
            let x = pos[i as usize];
            (i, code, [x[0] + s[0], x[1] + s[1]])
        }
    };
    // A candidate pair of leaves `a`, `b` kept when the disks are closer than
    // `r_i + r_j + skin`, as `(i, j, shift of j)` with `i < j`.
    let accept = |a: usize, b: usize| -> Option<(u32, u32, u8)> {
        if a >= n && b >= n {
            return None;
        }
        let (ia, ca, xa) = leaf(a);
        let (ib, cb, xb) = leaf(b);
        if ia == ib {
            return None;
        }
        let dx = xb[0] - xa[0];
        let dy = xb[1] - xa[1];
        let reach = radius[ia as usize] + radius[ib as usize] + skin;
        if dx * dx + dy * dy >= reach * reach {
            return None;
        }
        let (sa, sb) = (shift_offsets(ca), shift_offsets(cb));
        Some(if ia < ib {
            (ia, ib, shift_code(sb.0 - sa.0, sb.1 - sa.1))
        } else {
            (ib, ia, shift_code(sa.0 - sb.0, sa.1 - sb.1))
        })
    };
    let leaves = n + ghosts.len();
    let rmin = radius.iter().cloned().fold(f64::INFINITY, f64::min);
    let grid = match broadphase {
        Broadphase::Grid => true,
        Broadphase::Bvh => false,
        Broadphase::Auto => rmax <= GRID_RADIUS_RATIO * rmin,
    };
    let mut pairs = grid
        .then(|| grid_pairs(leaves, &leaf, cut, &accept))
        .flatten()
        .unwrap_or_else(|| bvh_pairs(leaves, &leaf, radius, 0.5 * skin, &accept));
    pairs.par_sort_unstable();
    pairs.dedup();
    pairs
}

/// How candidate pairs are found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Broadphase {
    /// The grid when the radii differ by at most [`GRID_RADIUS_RATIO`], else the Bvh.
    Auto,
    /// A uniform grid of cells of side `2 r_max + skin` (the Bvh when the grid would
    /// have more than a few cells per disk). Chosen explicitly only by the tests.
    #[cfg_attr(not(test), allow(dead_code))]
    Grid,
    /// parry's `Bvh` over the disks' boxes. Chosen explicitly only by the tests.
    #[cfg_attr(not(test), allow(dead_code))]
    Bvh,
}

/// Largest `r_max / r_min` for which the grid is used [choice]: its cells are sized by
/// the largest disk, so with a wide size range a cell holds many small disks and the
/// Bvh, which sizes each box by its own disk, tests fewer candidates.
const GRID_RADIUS_RATIO: f64 = 3.0;

type Leaf<'a> = dyn Fn(usize) -> (u32, u8, [f64; 2]) + Sync + 'a;
type Accept<'a> = dyn Fn(usize, usize) -> Option<(u32, u32, u8)> + Sync + 'a;

/// Candidates from a uniform grid: leaves binned by a counting sort into square cells
/// of side `cut` (at least the reach of any pair), each cell meeting itself and four
/// of its neighbours (the other four meet it). Eight bytes per leaf and four per cell,
/// against the Bvh's tree of boxes. `None` when the leaves spread over more than four
/// cells per leaf (disks flying far apart), where the Bvh is the better tool.
fn grid_pairs(
    leaves: usize,
    leaf: &Leaf,
    cut: f64,
    accept: &Accept,
) -> Option<Vec<(u32, u32, u8)>> {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for k in 0..leaves {
        let x = leaf(k).2;
        for a in 0..2 {
            lo[a] = lo[a].min(x[a]);
            hi[a] = hi[a].max(x[a]);
        }
    }
    if !(cut > 0.0 && lo.iter().chain(&hi).all(|v| v.is_finite())) {
        return None;
    }
    let span = |a: usize| ((hi[a] - lo[a]) / cut).floor() + 1.0;
    let (sx, sy) = (span(0), span(1));
    if sx * sy > 4.0 * leaves as f64 + 16.0 {
        return None;
    }
    let (nx, ny) = (sx as usize, sy as usize);
    let cell_of = |x: [f64; 2]| -> usize {
        let cx = (((x[0] - lo[0]) / cut) as usize).min(nx - 1);
        let cy = (((x[1] - lo[1]) / cut) as usize).min(ny - 1);
        cy * nx + cx
    };
    let cells: Vec<u32> = (0..leaves)
        .into_par_iter()
        .map(|k| cell_of(leaf(k).2) as u32)
        .collect();
    let mut start = vec![0u32; nx * ny + 1];
    for &c in &cells {
        start[c as usize + 1] += 1;
    }
    for c in 0..nx * ny {
        start[c + 1] += start[c];
    }
    let mut order = vec![0u32; leaves];
    {
        let mut fill = start.clone();
        for (k, &c) in cells.iter().enumerate() {
            order[fill[c as usize] as usize] = k as u32;
            fill[c as usize] += 1;
        }
    }
    drop(cells);
    let members = |c: usize| &order[start[c] as usize..start[c + 1] as usize];
    let pairs = (0..ny)
        .into_par_iter()
        .flat_map_iter(|cy| {
            let mut out = Vec::new();
            for cx in 0..nx {
                let here = members(cy * nx + cx);
                for (k, &a) in here.iter().enumerate() {
                    for &b in &here[k + 1..] {
                        out.extend(accept(a as usize, b as usize));
                    }
                }
                // The forward half of the 8 neighbours: (+1, 0), (-1, +1), (0, +1), (+1, +1).
                for (dx, dy) in [(1isize, 0isize), (-1, 1), (0, 1), (1, 1)] {
                    let (x, y) = (cx as isize + dx, cy as isize + dy);
                    if x < 0 || x >= nx as isize || y >= ny as isize {
                        continue;
                    }
                    let there = members(y as usize * nx + x as usize);
                    for &a in here {
                        for &b in there {
                            out.extend(accept(a as usize, b as usize));
                        }
                    }
                }
            }
            out
        })
        .collect();
    Some(pairs)
}

/// Candidates from parry's `Bvh` over the leaves' boxes (`radius + half` around each
/// centre).
fn bvh_pairs(
    leaves: usize,
    leaf: &Leaf,
    radius: &[f64],
    half: f64,
    accept: &Accept,
) -> Vec<(u32, u32, u8)> {
    let aabbs: Vec<Aabb> = (0..leaves)
        .into_par_iter()
        .map(|k| {
            let (i, _, x) = leaf(k);
            let e = radius[i as usize] + half;
            Aabb::new(
                Vector::new(x[0] - e, x[1] - e),
                Vector::new(x[0] + e, x[1] + e),
            )
        })
        .collect();
    let bvh = Bvh::from_leaves(BvhBuildStrategy::Binned, &aabbs);
    drop(aabbs);
    let mut pairs: Vec<(u32, u32, u8)> = Vec::with_capacity(4 * leaves);
    let mut workspace = BvhWorkspace::default();
    bvh.traverse_bvtt_single_tree::<false>(&mut workspace, &mut |a, b| {
        pairs.extend(accept(a as usize, b as usize));
    });
    pairs
}

/// Candidate disk–wall pairs `(particle, wall)` sorted by particle then wall.
pub(crate) fn wall_pairs(
    pos: &[[f64; 2]],
    radius: &[f64],
    skin: f64,
    walls: &[([f64; 2], [f64; 2])],
) -> Vec<(u32, u32)> {
    if walls.is_empty() {
        return Vec::new();
    }
    pos.par_iter()
        .zip(radius.par_iter())
        .enumerate()
        .flat_map_iter(|(i, (x, &r))| {
            walls.iter().enumerate().filter_map(move |(w, (p, n))| {
                let dist = (x[0] - p[0]) * n[0] + (x[1] - p[1]) * n[1];
                (dist < r + skin).then_some((i as u32, w as u32))
            })
        })
        .collect()
}

/// The gather index: where each particle's net force comes from, in a fixed order.
///
/// The pair list is sorted by its first particle, so the pairs in which a particle is
/// `i` are one range of it (`first[k]..first[k + 1]`), not listed again. Its pairs as
/// `j`, then its wall pairs, are `entries[offsets[k]..offsets[k + 1]]`: a disk-pair
/// entry is the pair's index, a wall entry `WALL_BIT | q`. [`GatherRef::visit`] goes
/// through a particle's j sides, its i sides and its walls, each in list order: the
/// pair list's own order (every pair in which a particle is `j` comes before those in
/// which it is `i`, as `i < j`), then the walls. Listing the i sides as entries too
/// took 4 bytes more per pair.
#[derive(Debug, Clone)]
pub(crate) struct Gather {
    pub first: Vec<u32>,
    pub offsets: Vec<u32>,
    pub entries: Vec<u32>,
}

impl Default for Gather {
    fn default() -> Self {
        Gather {
            first: vec![0],
            offsets: vec![0],
            entries: Vec::new(),
        }
    }
}

/// One contribution to a particle's net force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Entry {
    /// Disk pair `k`, the particle on its `side` (0 as `i`, 1 as `j`).
    Pair { k: usize, side: usize },
    /// Wall pair `q`.
    Wall(usize),
}

/// A view of a [`Gather`], or of one chunk of particles' share of it (its `first`
/// and `offsets` cut to the chunk, indexed from 0; `entries` whole).
#[derive(Clone, Copy)]
pub(crate) struct GatherRef<'a> {
    first: &'a [u32],
    offsets: &'a [u32],
    entries: &'a [u32],
}

impl Gather {
    /// Builds the index of `n` particles' `pairs` (sorted by their first particle,
    /// `i < j`) and `wall_pairs`.
    pub fn new(n: usize, pairs: &[[u32; 2]], wall_pairs: &[(u32, u32)]) -> Self {
        debug_assert!(
            pairs.windows(2).all(|w| w[0][0] <= w[1][0]) && pairs.iter().all(|p| p[0] < p[1]),
            "the pair list is sorted by its first particle, i < j"
        );
        let mut first = vec![0u32; n + 1];
        let mut offsets = vec![0u32; n + 1];
        for &[i, j] in pairs {
            first[i as usize + 1] += 1;
            offsets[j as usize + 1] += 1;
        }
        for &(i, _) in wall_pairs {
            offsets[i as usize + 1] += 1;
        }
        for k in 0..n {
            first[k + 1] += first[k];
            offsets[k + 1] += offsets[k];
        }
        // `offsets[k]` (k's start) serves as k's fill cursor, so no second array is
        // needed (a copy set the peak memory of a rebuild). Filled, it holds k's end,
        // k + 1's start: shifting up by one puts every start back.
        let mut entries = vec![0u32; offsets[n] as usize];
        for (p, &[_, j]) in pairs.iter().enumerate() {
            entries[offsets[j as usize] as usize] = p as u32;
            offsets[j as usize] += 1;
        }
        for (q, &(i, _)) in wall_pairs.iter().enumerate() {
            entries[offsets[i as usize] as usize] = WALL_BIT | q as u32;
            offsets[i as usize] += 1;
        }
        offsets.copy_within(0..n, 1);
        offsets[0] = 0;
        Gather {
            first,
            offsets,
            entries,
        }
    }

    pub fn view(&self) -> GatherRef<'_> {
        GatherRef {
            first: &self.first,
            offsets: &self.offsets,
            entries: &self.entries,
        }
    }

    /// Bytes held.
    pub fn heap_bytes(&self) -> usize {
        (self.first.capacity() + self.offsets.capacity() + self.entries.capacity()) * 4
    }
}

impl<'a> GatherRef<'a> {
    /// The share of particles `base..base + len`, indexed from 0.
    pub fn chunk(self, base: usize, len: usize) -> Self {
        GatherRef {
            first: &self.first[base..=base + len],
            offsets: &self.offsets[base..=base + len],
            entries: self.entries,
        }
    }

    /// The pairs in which particle `k` is `i`: a range of the pair list.
    #[inline(always)]
    pub fn pairs_as_i(&self, k: usize) -> std::ops::Range<usize> {
        self.first[k] as usize..self.first[k + 1] as usize
    }

    /// Particle `k`'s listed entries: its pairs as `j` by index, then its walls.
    #[inline(always)]
    pub fn listed(&self, k: usize) -> &'a [u32] {
        &self.entries[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }

    /// Where particle `k`'s contributions start in the sequence of all of them, in
    /// [`GatherRef::visit`]'s order.
    #[cfg(test)]
    pub fn start(&self, k: usize) -> usize {
        (self.offsets[k] + self.first[k]) as usize
    }

    /// Calls `f` on each of particle `k`'s contributions: its j sides, its i sides,
    /// then its walls, each in list order.
    #[inline(always)]
    pub fn visit(&self, k: usize, mut f: impl FnMut(Entry)) {
        let es = self.listed(k);
        let nj = es
            .iter()
            .position(|&e| e & WALL_BIT != 0)
            .unwrap_or(es.len());
        for &e in &es[..nj] {
            f(Entry::Pair {
                k: e as usize,
                side: 1,
            });
        }
        for p in self.pairs_as_i(k) {
            f(Entry::Pair { k: p, side: 0 });
        }
        for &e in &es[nj..] {
            f(Entry::Wall((e & !WALL_BIT) as usize));
        }
    }

    /// Writes the contributions of particles `p..hi`, from particle `p`'s `skip`-th on,
    /// into `out` (a pair as its index, a wall as `WALL_BIT | q`) until it is full;
    /// returns how many it wrote.
    #[cfg(test)]
    pub fn fill(&self, p: usize, skip: usize, hi: usize, out: &mut [u32]) -> usize {
        let mut n = 0;
        for q in p..hi {
            if n == out.len() {
                break;
            }
            let mut seen = 0;
            let from = if q == p { skip } else { 0 };
            self.visit(q, |e| {
                if seen >= from && n < out.len() {
                    out[n] = match e {
                        Entry::Pair { k, .. } => k as u32,
                        Entry::Wall(w) => WALL_BIT | w as u32,
                    };
                    n += 1;
                }
                seen += 1;
            });
        }
        n
    }
}

fn spread_bits(mut v: u64) -> u64 {
    v &= 0xFFFF_FFFF;
    v = (v | (v << 16)) & 0x0000_FFFF_0000_FFFF;
    v = (v | (v << 8)) & 0x00FF_00FF_00FF_00FF;
    v = (v | (v << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
    v = (v | (v << 2)) & 0x3333_3333_3333_3333;
    v = (v | (v << 1)) & 0x5555_5555_5555_5555;
    v
}

/// The permutation that orders particles along a Morton (Z-order) curve of cells of
/// size `cell`: `perm[new] = old`. Ties keep the current order, so it is deterministic.
pub(crate) fn morton_order(pos: &[[f64; 2]], cell: f64) -> Vec<u32> {
    let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
    for x in pos {
        for a in 0..2 {
            lo[a] = lo[a].min(x[a]);
            hi[a] = hi[a].max(x[a]);
        }
    }
    let max_cells = u32::MAX as f64;
    let keys: Vec<(u64, u32)> = pos
        .par_iter()
        .enumerate()
        .map(|(i, x)| {
            let cx = ((x[0] - lo[0]) / cell).floor().clamp(0.0, max_cells) as u64;
            let cy = ((x[1] - lo[1]) / cell).floor().clamp(0.0, max_cells) as u64;
            (spread_bits(cx) | (spread_bits(cy) << 1), i as u32)
        })
        .collect();
    let mut keys = keys;
    keys.par_sort_unstable();
    keys.into_iter().map(|(_, i)| i).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(pos: &[[f64; 2]], r: &[f64], skin: f64, len: [f64; 2]) -> Vec<(u32, u32, u8)> {
        let mut out = Vec::new();
        for i in 0..pos.len() {
            for j in i + 1..pos.len() {
                for code in 0..9u8 {
                    let (sx, sy) = shift_offsets(code);
                    if (sx != 0 && len[0] == 0.0) || (sy != 0 && len[1] == 0.0) {
                        continue;
                    }
                    let s = shift_vector(code, len);
                    let dx = pos[j][0] + s[0] - pos[i][0];
                    let dy = pos[j][1] + s[1] - pos[i][1];
                    let reach = r[i] + r[j] + skin;
                    if dx * dx + dy * dy < reach * reach {
                        out.push((i as u32, j as u32, code));
                    }
                }
            }
        }
        out.sort_unstable();
        out
    }

    #[test]
    fn pairs_match_brute_force_with_and_without_periodicity() {
        let mut rng = crate::rng::Rng::new(3);
        let n = 400;
        let pos: Vec<[f64; 2]> = (0..n)
            .map(|_| [rng.range(0.0, 1.0), rng.range(0.0, 1.0)])
            .collect();
        let r: Vec<f64> = (0..n).map(|_| rng.range(0.01, 0.03)).collect();
        let skin = 0.01;
        for bp in [Broadphase::Auto, Broadphase::Grid, Broadphase::Bvh] {
            let p = |periodic| disk_pairs_by(&pos, &r, skin, periodic, bp);
            assert_eq!(p([None, None]), brute(&pos, &r, skin, [0.0, 0.0]), "{bp:?}");
            let got = p([Some([0.0, 1.0]), Some([0.0, 1.0])]);
            assert_eq!(got, brute(&pos, &r, skin, [1.0, 1.0]), "{bp:?}");
            assert!(
                got.iter().any(|p| p.2 != NO_SHIFT),
                "the test must exercise images"
            );
            let got = p([Some([0.0, 1.0]), None]);
            assert_eq!(got, brute(&pos, &r, skin, [1.0, 0.0]), "{bp:?}");
        }
    }

    #[test]
    fn grid_gives_way_to_the_bvh_for_scattered_disks() {
        // Two clusters 1e4 diameters apart: a grid would need ~1e8 cells for 40 disks.
        let mut pos: Vec<[f64; 2]> = (0..20).map(|k| [0.01 * k as f64, 0.0]).collect();
        pos.extend((0..20).map(|k| [100.0 + 0.01 * k as f64, 0.0]));
        let r = vec![0.005; pos.len()];
        let cut = 2.0 * 0.005 + 0.001;
        let leaf = |k: usize| (k as u32, NO_SHIFT, pos[k]);
        let accept = |_: usize, _: usize| None;
        assert!(grid_pairs(pos.len(), &leaf, cut, &accept).is_none());
        let got = disk_pairs_by(&pos, &r, 0.001, [None, None], Broadphase::Grid);
        assert_eq!(got, brute(&pos, &r, 0.001, [0.0, 0.0]));
        assert_eq!(got.len(), 38);
    }

    #[test]
    fn the_grid_serves_near_monodisperse_disks_only() {
        // A radius ratio of 100: Auto takes the Bvh; the grid, forced, holds ten
        // small disks per large-disk cell and finds the same list.
        let mut rng = crate::rng::Rng::new(5);
        let pos: Vec<[f64; 2]> = (0..300)
            .map(|_| [rng.range(0.0, 1.0), rng.range(0.0, 1.0)])
            .collect();
        let r: Vec<f64> = (0..300)
            .map(|k| if k % 10 == 0 { 0.05 } else { 0.0005 })
            .collect();
        let want = brute(&pos, &r, 0.001, [0.0, 0.0]);
        for bp in [Broadphase::Auto, Broadphase::Grid, Broadphase::Bvh] {
            assert_eq!(disk_pairs_by(&pos, &r, 0.001, [None, None], bp), want);
        }
    }

    #[test]
    fn gather_lists_each_pair_on_both_sides_in_list_order() {
        let pairs = [[0, 1], [0, 2], [1, 2]];
        let walls = [(2, 0), (0, 1)];
        let g = Gather::new(3, &pairs, &walls);
        assert_eq!(g.first, vec![0, 2, 3, 3]);
        assert_eq!(g.offsets, vec![0, 1, 2, 5]);
        assert_eq!(g.entries, vec![WALL_BIT | 1, 0, 1, 2, WALL_BIT]);
        let seen = |k: usize| {
            let mut v = Vec::new();
            g.view().visit(k, |e| v.push(e));
            v
        };
        let pair = |k, side| Entry::Pair { k, side };
        assert_eq!(seen(0), vec![pair(0, 0), pair(1, 0), Entry::Wall(1)]);
        assert_eq!(seen(1), vec![pair(0, 1), pair(2, 0)]);
        assert_eq!(seen(2), vec![pair(1, 1), pair(2, 1), Entry::Wall(0)]);
        // The contributions of every particle in sequence, cut anywhere.
        let all = [0, 1, WALL_BIT | 1, 0, 2, 1, 2, WALL_BIT];
        for (p, skip) in [(0, 0), (0, 2), (1, 1), (2, 0), (2, 3)] {
            let mut out = [u32::MAX; 4];
            let got = g.view().fill(p, skip, 3, &mut out);
            let from = g.view().start(p) + skip;
            let want = &all[from..(from + 4).min(all.len())];
            assert_eq!(&out[..got], want, "{p} {skip}");
        }
    }

    #[test]
    fn morton_order_is_a_permutation() {
        let pos = [[0.9, 0.9], [0.1, 0.1], [0.9, 0.1], [0.1, 0.9]];
        let perm = morton_order(&pos, 0.5);
        assert_eq!(perm, vec![1, 2, 3, 0]);
    }
}
