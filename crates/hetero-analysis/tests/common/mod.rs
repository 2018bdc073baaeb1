//! Synthetic packings shared by the integration tests.
#![allow(dead_code)]

use hetero_analysis::SplitMix64;

/// Hexagonal (triangular) lattice of `nx` x `ny` sites with spacing `a`, rotated by
/// `angle` about the origin and shifted by `offset`.
pub fn hex_lattice(nx: usize, ny: usize, a: f64, angle: f64, offset: [f64; 2]) -> Vec<[f64; 2]> {
    let (c, s) = (angle.cos(), angle.sin());
    let h = a * 3f64.sqrt() / 2.0;
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let x = i as f64 * a + if j % 2 == 1 { 0.5 * a } else { 0.0 };
            let y = j as f64 * h;
            out.push([offset[0] + c * x - s * y, offset[1] + s * x + c * y]);
        }
    }
    out
}

/// Square lattice with spacing `a`.
pub fn square_lattice(nx: usize, ny: usize, a: f64, angle: f64, offset: [f64; 2]) -> Vec<[f64; 2]> {
    let (c, s) = (angle.cos(), angle.sin());
    let mut out = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (i as f64 * a, j as f64 * a);
            out.push([offset[0] + c * x - s * y, offset[1] + s * x + c * y]);
        }
    }
    out
}

/// A seeded random permutation (Fisher–Yates).
pub fn permutation(n: usize, seed: u64) -> Vec<usize> {
    let mut rng = SplitMix64::new(seed);
    let mut p: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        p.swap(i, j);
    }
    p
}

/// Each point moved by a uniform random offset in `[-amp, amp]^2`.
pub fn jitter(points: &[[f64; 2]], amp: f64, seed: u64) -> Vec<[f64; 2]> {
    let mut rng = SplitMix64::new(seed);
    points
        .iter()
        .map(|p| [p[0] + rng.uniform(-amp, amp), p[1] + rng.uniform(-amp, amp)])
        .collect()
}

/// Pairs of points closer than `cutoff` (brute force), `i < j`, in lexicographic order.
pub fn pairs_within(points: &[[f64; 2]], cutoff: f64) -> Vec<[usize; 2]> {
    let mut out = Vec::new();
    for i in 0..points.len() {
        for j in i + 1..points.len() {
            let (dx, dy) = (points[j][0] - points[i][0], points[j][1] - points[i][1]);
            if dx * dx + dy * dy < cutoff * cutoff {
                out.push([i, j]);
            }
        }
    }
    out
}

/// Pairs closer than `cutoff` using a cell list: for large lattices.
pub fn pairs_within_fast(points: &[[f64; 2]], cutoff: f64) -> Vec<[usize; 2]> {
    let nb = hetero_analysis::k_nearest(points, 8.min(points.len() - 1)).unwrap();
    let mut out = Vec::new();
    for i in 0..points.len() {
        for &j in nb.of(i) {
            if j > i {
                let (dx, dy) = (points[j][0] - points[i][0], points[j][1] - points[i][1]);
                if dx * dx + dy * dy < cutoff * cutoff {
                    out.push([i, j]);
                }
            }
        }
    }
    out.sort_unstable();
    out
}

/// Contact point (the midpoint, equal disks) of each pair.
pub fn midpoints(points: &[[f64; 2]], pairs: &[[usize; 2]]) -> Vec<[f64; 2]> {
    pairs
        .iter()
        .map(|&[i, j]| {
            [
                0.5 * (points[i][0] + points[j][0]),
                0.5 * (points[i][1] + points[j][1]),
            ]
        })
        .collect()
}

/// Unit vector from `i` to `j`.
pub fn unit(points: &[[f64; 2]], i: usize, j: usize) -> [f64; 2] {
    let (dx, dy) = (points[j][0] - points[i][0], points[j][1] - points[i][1]);
    let l = dx.hypot(dy);
    [dx / l, dy / l]
}

/// Maximum absolute entry of a 2x2 tensor difference.
pub fn max_diff(a: [[f64; 2]; 2], b: [[f64; 2]; 2]) -> f64 {
    let mut m: f64 = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            m = m.max((a[i][j] - b[i][j]).abs());
        }
    }
    m
}
