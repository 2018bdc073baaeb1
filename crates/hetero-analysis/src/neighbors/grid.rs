//! A uniform cell grid over a point set: exact k-nearest and fixed-radius queries.

use rayon::prelude::*;

/// A k-nearest candidate: squared distance, index, and offset `q - x` from the query.
pub(crate) type Candidate = (f64, usize, [f64; 2]);

/// Points bucketed into square cells by a counting sort (build O(N), sequential, so the
/// order of points inside a cell — ascending index — never depends on threads).
pub(crate) struct Grid<'a> {
    points: &'a [[f64; 2]],
    origin: [f64; 2],
    cell: f64,
    nx: usize,
    ny: usize,
    /// `start[c]..start[c + 1]` indexes `items` for cell `c = iy * nx + ix`.
    start: Vec<usize>,
    /// Point indices in cell order.
    items: Vec<usize>,
    /// The points themselves in cell order, so a cell scan reads contiguous memory.
    sorted: Vec<[f64; 2]>,
}

impl<'a> Grid<'a> {
    /// A grid with about `occupancy` points per cell (for k nearest, `occupancy ~ k/2`
    /// keeps the search to two rings). The cell count is bounded by `~3N/occupancy + 1`
    /// even for collinear or clustered points.
    pub(crate) fn new(points: &'a [[f64; 2]], occupancy: f64) -> Self {
        let n = points.len().max(1) as f64;
        let (lo, hi) = crate::geometry::bounding_box(points);
        let (wx, wy) = if points.is_empty() {
            (0.0, 0.0)
        } else {
            (hi[0] - lo[0], hi[1] - lo[1])
        };
        let mut cell = (wx * wy * occupancy / n)
            .sqrt()
            .max(wx.max(wy) * occupancy / n);
        if !(cell > 0.0 && cell.is_finite()) {
            cell = 1.0;
        }
        Self::with_cell(points, cell)
    }

    /// A grid with cells of side `cell` [m] (clamped so there are at most ~4N cells).
    pub(crate) fn with_cell(points: &'a [[f64; 2]], cell: f64) -> Self {
        let (lo, hi) = if points.is_empty() {
            ([0.0; 2], [0.0; 2])
        } else {
            crate::geometry::bounding_box(points)
        };
        let n = points.len().max(1) as f64;
        let (wx, wy) = (hi[0] - lo[0], hi[1] - lo[1]);
        let floor = (wx * wy / (4.0 * n)).sqrt().max(wx.max(wy) / (4.0 * n));
        let cell = if cell > floor {
            cell
        } else if floor > 0.0 {
            floor
        } else {
            1.0
        };
        let nx = ((wx / cell).floor() as usize + 1).max(1);
        let ny = ((wy / cell).floor() as usize + 1).max(1);
        let mut grid = Grid {
            points,
            origin: lo,
            cell,
            nx,
            ny,
            start: vec![0; nx * ny + 1],
            items: Vec::new(),
            sorted: Vec::new(),
        };
        let cells: Vec<usize> = points.iter().map(|p| grid.cell_index(*p)).collect();
        for &c in &cells {
            grid.start[c + 1] += 1;
        }
        for c in 0..nx * ny {
            grid.start[c + 1] += grid.start[c];
        }
        let mut fill = grid.start.clone();
        grid.items = vec![0; points.len()];
        for (i, &c) in cells.iter().enumerate() {
            grid.items[fill[c]] = i;
            fill[c] += 1;
        }
        grid.sorted = grid.items.iter().map(|&i| points[i]).collect();
        grid
    }

    /// Margin [m] taken off the distance to an unvisited cell before a search may stop.
    /// A cell edge `origin + c * cell` is rounded to the precision of the coordinates,
    /// about `eps * |x|`, while the cell a point falls in is decided from `x - origin`:
    /// with coordinates offset far from zero (1e6 m against millimetre cells) that
    /// rounding outgrows any fixed fraction of a cell. So the margin is 1e-9 cells plus
    /// 8 eps times the largest coordinate magnitude; a larger margin only sends more
    /// queries to the ring search, never changes a result.
    fn slack(&self) -> f64 {
        let far = self.origin[0]
            .abs()
            .max(self.origin[1].abs())
            .max((self.origin[0] + self.nx as f64 * self.cell).abs())
            .max((self.origin[1] + self.ny as f64 * self.cell).abs());
        1e-9 * self.cell + 8.0 * f64::EPSILON * far
    }

    /// Point indices in cell order: visiting queries in this order keeps neighbouring
    /// cells hot in cache.
    pub(crate) fn cell_order(&self) -> &[usize] {
        &self.items
    }

    #[inline]
    fn coord(&self, x: f64, axis: usize, n: usize) -> usize {
        let t = ((x - self.origin[axis]) / self.cell).floor();
        if t <= 0.0 { 0 } else { (t as usize).min(n - 1) }
    }

    #[inline]
    fn cell_index(&self, p: [f64; 2]) -> usize {
        self.coord(p[1], 1, self.ny) * self.nx + self.coord(p[0], 0, self.nx)
    }

    /// Indices and positions of the points in cell `(ix, iy)`, ascending index.
    #[inline]
    fn cell_items(&self, ix: usize, iy: usize) -> (&[usize], &[[f64; 2]]) {
        let c = iy * self.nx + ix;
        let r = self.start[c]..self.start[c + 1];
        (&self.items[r.clone()], &self.sorted[r])
    }

    /// The `k` points nearest to point `p` (itself excluded), ordered by
    /// `(squared distance, index)` — so ties are broken by the smaller index, whatever
    /// order the cells are visited in. Writes `(d2, index, offset)` into `best` (cleared first).
    ///
    /// Exact: the ring search stops only when the k-th squared distance is strictly below
    /// the squared distance to every unvisited cell (less the margin [`Grid::slack`]
    /// against rounding in the cell assignment), so a point that ties or beats the k-th is
    /// never missed.
    pub(crate) fn k_nearest_into(&self, p: usize, k: usize, best: &mut Vec<Candidate>) {
        best.clear();
        let x = self.points[p];
        let cx = self.coord(x[0], 0, self.nx) as isize;
        let cy = self.coord(x[1], 1, self.ny) as isize;
        let (nx, ny) = (self.nx as isize, self.ny as isize);
        let max_ring = nx.max(ny);
        let slack = self.slack();
        let mut r: isize = 0;
        loop {
            let mut visit = |ix: isize, iy: isize| {
                if ix < 0 || iy < 0 || ix >= nx || iy >= ny {
                    return;
                }
                let (ids, pts) = self.cell_items(ix as usize, iy as usize);
                for (&j, q) in ids.iter().zip(pts) {
                    if j == p {
                        continue;
                    }
                    let (dx, dy) = (q[0] - x[0], q[1] - x[1]);
                    insert_best(best, k, (dx * dx + dy * dy, j, [dx, dy]));
                }
            };
            if r == 0 {
                visit(cx, cy);
            } else {
                for ix in cx - r..=cx + r {
                    visit(ix, cy - r);
                    visit(ix, cy + r);
                }
                for iy in cy - r + 1..cy + r {
                    visit(cx - r, iy);
                    visit(cx + r, iy);
                }
            }
            if r >= max_ring {
                return;
            }
            // Distance from x to the nearest cell outside the visited block; sides that
            // reach the grid edge have nothing beyond them.
            let mut bound = f64::INFINITY;
            if cx - r > 0 {
                bound = bound.min(x[0] - (self.origin[0] + (cx - r) as f64 * self.cell));
            }
            if cx + r < nx - 1 {
                bound = bound.min(self.origin[0] + (cx + r + 1) as f64 * self.cell - x[0]);
            }
            if cy - r > 0 {
                bound = bound.min(x[1] - (self.origin[1] + (cy - r) as f64 * self.cell));
            }
            if cy + r < ny - 1 {
                bound = bound.min(self.origin[1] + (cy + r + 1) as f64 * self.cell - x[1]);
            }
            if bound == f64::INFINITY {
                return;
            }
            if best.len() == k {
                let b = (bound - slack).max(0.0);
                if best[k - 1].0 < b * b {
                    return;
                }
            }
            r += 1;
        }
    }

    /// Exact k nearest of every point, in cell order, batched by cell: each cell gathers the
    /// points of its 3x3 block once (three contiguous runs of the cell-ordered arrays),
    /// every query of the cell keeps its k best among them, and accepts them when the
    /// k-th squared distance is strictly below the squared distance to the block's outer
    /// edge (less [`Grid::slack`]); otherwise it falls back to the ring search
    /// [`Grid::k_nearest_into`]. Same result as the ring search, for any schedule.
    ///
    /// Returns, per cell-ordered slot, the k neighbour ids (row-major) and `(smallest id at
    /// distance 0 or usize::MAX, f(candidates))`.
    pub(crate) fn knn_in_cell_order<T: Send + Clone + Default>(
        &self,
        k: usize,
        f: impl Fn(&[Candidate]) -> T + Sync,
    ) -> (Vec<usize>, Vec<(usize, T)>) {
        let n = self.points.len();
        let (nx, ny) = (self.nx, self.ny);
        let mut rows = vec![0usize; n * k];
        let mut extra = vec![(usize::MAX, T::default()); n];
        let mut jobs = Vec::with_capacity(ny);
        let (mut rrest, mut erest) = (&mut rows[..], &mut extra[..]);
        for iy in 0..ny {
            let len = self.start[(iy + 1) * nx] - self.start[iy * nx];
            let (r, rr) = rrest.split_at_mut(len * k);
            let (e, er) = erest.split_at_mut(len);
            jobs.push((iy, r, e));
            rrest = rr;
            erest = er;
        }
        let slack = self.slack();
        jobs.into_par_iter().for_each_init(
            || (Vec::<usize>::new(), Vec::<Candidate>::new()),
            |(cand, best), (iy, rows, extra)| {
                let base = self.start[iy * nx];
                let (y0, y1) = (iy.saturating_sub(1), (iy + 1).min(ny - 1));
                for ix in 0..nx {
                    let c = iy * nx + ix;
                    let (s0, s1) = (self.start[c], self.start[c + 1]);
                    if s0 == s1 {
                        continue;
                    }
                    let (x0, x1) = (ix.saturating_sub(1), (ix + 1).min(nx - 1));
                    // Own cell first: its points are the likeliest neighbours, so the k
                    // best fill early and later candidates are mostly fast rejects.
                    cand.clear();
                    cand.extend(s0..s1);
                    for yy in y0..=y1 {
                        let run = self.start[yy * nx + x0]..self.start[yy * nx + x1 + 1];
                        if yy == iy {
                            cand.extend(run.clone().filter(|t| !(s0..s1).contains(t)));
                        } else {
                            cand.extend(run);
                        }
                    }
                    for s in s0..s1 {
                        let p = self.items[s];
                        let x = self.sorted[s];
                        best.clear();
                        for &t in cand.iter() {
                            if t == s {
                                continue;
                            }
                            let q = self.sorted[t];
                            let (dx, dy) = (q[0] - x[0], q[1] - x[1]);
                            let d2 = dx * dx + dy * dy;
                            // Fast reject before touching `items`; equal distances go on
                            // to the index comparison.
                            if best.len() == k && d2 > best[k - 1].0 {
                                continue;
                            }
                            insert_best(best, k, (d2, self.items[t], [dx, dy]));
                        }
                        let mut bound = f64::INFINITY;
                        if x0 > 0 {
                            bound = bound.min(x[0] - (self.origin[0] + x0 as f64 * self.cell));
                        }
                        if x1 < nx - 1 {
                            bound = bound.min(self.origin[0] + (x1 + 1) as f64 * self.cell - x[0]);
                        }
                        if y0 > 0 {
                            bound = bound.min(x[1] - (self.origin[1] + y0 as f64 * self.cell));
                        }
                        if y1 < ny - 1 {
                            bound = bound.min(self.origin[1] + (y1 + 1) as f64 * self.cell - x[1]);
                        }
                        let b = (bound - slack).max(0.0);
                        let accepted =
                            best.len() == k && (bound == f64::INFINITY || best[k - 1].0 < b * b);
                        if !accepted {
                            self.k_nearest_into(p, k, best);
                        }
                        let local = s - base;
                        let mut dup = usize::MAX;
                        for (slot, &(d2, j, _)) in
                            rows[local * k..(local + 1) * k].iter_mut().zip(best.iter())
                        {
                            *slot = j;
                            if d2 == 0.0 && dup == usize::MAX {
                                dup = j;
                            }
                        }
                        extra[local] = (dup, f(best));
                    }
                }
            },
        );
        (rows, extra)
    }

    /// Calls `f(j, d2)` for every point `j` with squared distance `d2 <= radius^2` from
    /// `x` (including a point at `x` itself), visiting cells row by row and points in
    /// ascending index within a cell.
    pub(crate) fn for_each_within(&self, x: [f64; 2], radius: f64, mut f: impl FnMut(usize, f64)) {
        let r2 = radius * radius;
        let ix0 = self.coord(x[0] - radius, 0, self.nx);
        let ix1 = self.coord(x[0] + radius, 0, self.nx);
        let iy0 = self.coord(x[1] - radius, 1, self.ny);
        let iy1 = self.coord(x[1] + radius, 1, self.ny);
        for iy in iy0..=iy1 {
            for ix in ix0..=ix1 {
                let (ids, pts) = self.cell_items(ix, iy);
                for (&j, q) in ids.iter().zip(pts) {
                    let (dx, dy) = (q[0] - x[0], q[1] - x[1]);
                    let d2 = dx * dx + dy * dy;
                    if d2 <= r2 {
                        f(j, d2);
                    }
                }
            }
        }
    }
}

/// Keep the `k` smallest candidates by `(d2, index)` in ascending order (insertion by
/// adjacent swaps: k is small, and a `Vec::insert` memmove costs more here).
#[inline]
fn insert_best(best: &mut Vec<Candidate>, k: usize, cand: Candidate) {
    let less = |a: &Candidate, b: &Candidate| a.0 < b.0 || (a.0 == b.0 && a.1 < b.1);
    if best.len() == k {
        if !less(&cand, &best[k - 1]) {
            return;
        }
        best[k - 1] = cand;
    } else {
        best.push(cand);
    }
    let mut i = best.len() - 1;
    while i > 0 && less(&best[i], &best[i - 1]) {
        best.swap(i, i - 1);
        i -= 1;
    }
}
