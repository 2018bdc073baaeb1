//! Regular packings: the hexagonal lattice (the `h -> 0` end of heterogeneity) and
//! seeded random perturbations of it.

use crate::rng::Rng;

/// A hexagonal lattice that tiles its periodic box exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct HexLattice {
    /// Site positions, row by row from the bottom.
    pub positions: Vec<[f64; 2]>,
    /// The box `[x0, y0, x1, y1]` the lattice tiles periodically.
    pub bounds: [f64; 4],
}

/// `nx` sites per row, `ny` rows (even, so the lattice tiles periodically along y),
/// nearest-neighbour distance `spacing`, lower-left corner at `origin`. Odd rows are
/// shifted by half a spacing.
pub fn hexagonal_lattice(nx: usize, ny: usize, spacing: f64, origin: [f64; 2]) -> HexLattice {
    let row = spacing * 3f64.sqrt() / 2.0;
    let mut positions = Vec::with_capacity(nx * ny);
    for j in 0..ny {
        let shift = if j % 2 == 1 { 0.5 * spacing } else { 0.0 };
        for i in 0..nx {
            positions.push([
                origin[0] + (i as f64 + 0.25) * spacing + shift,
                origin[1] + (j as f64 + 0.5) * row,
            ]);
        }
    }
    HexLattice {
        positions,
        bounds: [
            origin[0],
            origin[1],
            origin[0] + nx as f64 * spacing,
            origin[1] + ny as f64 * row,
        ],
    }
}

/// Moves every point by a displacement uniform in the square `[-amplitude,
/// amplitude]^2`, drawn from `rng` in point order.
pub fn perturb(positions: &mut [[f64; 2]], amplitude: f64, rng: &mut Rng) {
    for p in positions {
        p[0] += rng.range(-amplitude, amplitude);
        p[1] += rng.range(-amplitude, amplitude);
    }
}
