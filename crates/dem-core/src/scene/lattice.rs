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

/// A periodic hexagonal packing: `nx * ny` disks of `radius` on a hexagonal lattice
/// of `spacing` that tiles its periodic box, each moved by up to `jitter` along each
/// axis and wrapped back into the box, then given velocities uniform in
/// `[-speed, speed]^2` (none when `speed` is 0), all drawn from `seed`. With
/// `spacing < 2 radius` every disk starts with six overlapping neighbours: the dense
/// packing of the tests, the step bench and the LAMMPS comparison. Other parameters
/// are the scene defaults.
pub fn periodic_hex_packing(
    nx: usize,
    ny: usize,
    spacing: f64,
    radius: f64,
    jitter: f64,
    speed: f64,
    seed: u64,
) -> super::Scene {
    let lat = hexagonal_lattice(nx, ny, spacing, [0.0, 0.0]);
    let mut rng = Rng::new(seed);
    let mut pos = lat.positions;
    perturb(&mut pos, jitter, &mut rng);
    let [x0, y0, x1, y1] = lat.bounds;
    for p in pos.iter_mut() {
        p[0] = (p[0] - x0).rem_euclid(x1 - x0) + x0;
        p[1] = (p[1] - y0).rem_euclid(y1 - y0) + y0;
    }
    let velocities = if speed > 0.0 {
        (0..pos.len())
            .map(|_| [rng.range(-speed, speed), rng.range(-speed, speed)])
            .collect()
    } else {
        Vec::new()
    };
    let n = pos.len();
    super::Scene {
        positions: pos,
        radii: vec![radius; n],
        velocities,
        periodic: super::Periodic {
            x: Some([x0, x1]),
            y: Some([y0, y1]),
        },
        seed,
        ..super::Scene::default()
    }
}

/// The dense periodic packing of the step bench, the footprint example and the LAMMPS
/// comparison: [`periodic_hex_packing`] of `nx * ny` disks of radius 0.005 m at
/// spacing 0.0099 m, jittered by up to 2e-4 m, with velocities up to `speed`, seed 1;
/// the default (paper) material, no damping, a fixed step of 1e-6 s. `frictional`
/// keeps friction 0.3 with rotation (the general kernel); otherwise friction 0,
/// rotation-free (the frictionless specialisation).
pub fn dense_periodic_packing(nx: usize, ny: usize, speed: f64, frictional: bool) -> super::Scene {
    let mut material = super::Material::default();
    if !frictional {
        material.friction = 0.0;
    }
    super::Scene {
        material,
        damping: super::Damping::none(),
        time_step: super::TimeStep::Fixed(1e-6),
        physics: Some(super::Physics {
            friction: frictional,
            rotation: frictional,
            viscous_damping: false,
            rolling: false,
            track_energy: false,
        }),
        ..periodic_hex_packing(nx, ny, 0.0099, 0.005, 2e-4, speed, 1)
    }
}
