//! Initial arrangements of specimens: random placement with rejection at a reduced
//! radius (SPEC section 2, step 1) and perturbed hexagonal lattices. The expansion
//! and the cycling to equilibrium run in [`super::Biaxial`].

use crate::rng::Rng;

use super::ProtocolError;
use super::config::{SpecimenConfig, SpecimenKind};

/// An arrangement before any dynamics.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Centres, m.
    pub positions: Vec<[f64; 2]>,
    /// Radii as placed, m (reduced by the initial factor for the random kind).
    pub radii: Vec<f64>,
    /// The total radius multiplier that brings the placed disks to the target
    /// porosity: `sqrt((1 - n_target) / (1 - n_placed))` (1 for lattices).
    pub expansion: f64,
}

/// 2D porosity of disks of `radii` in a box of `area`: `1 - sum(pi r^2) / area`.
pub fn porosity(radii: &[f64], area: f64) -> f64 {
    1.0 - radii
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum::<f64>()
        / area
}

/// Draws the arrangement of `cfg` from `rng`.
pub fn place(cfg: &SpecimenConfig, rng: &mut Rng) -> Result<Placement, ProtocolError> {
    match cfg.kind {
        SpecimenKind::Random => place_random(cfg, rng),
        SpecimenKind::Hexagonal => {
            let p = place_hexagonal(cfg, rng);
            if p.positions.is_empty() {
                // A box narrower than a site plus its perturbation, or every site a
                // vacancy: an experiment without disks is a mistake, not a result.
                return Err(ProtocolError::InvalidParameter {
                    field: "specimen.width",
                    value: format!("{} x {}", cfg.width, cfg.height),
                    reason: "no hexagonal site fits the box (each needs 2 (1 + perturbation) radius_max across), or every site was left vacant",
                });
            }
            Ok(p)
        }
    }
}

fn draw_radius(cfg: &SpecimenConfig, rng: &mut Rng) -> f64 {
    if cfg.radius_max > cfg.radius_min {
        rng.range(cfg.radius_min, cfg.radius_max)
    } else {
        cfg.radius_min
    }
}

/// Final radii are drawn until their solid area reaches `(1 - n) A` (for identical
/// disks, the nearest count); disks of radius `f r` are then placed one by one at
/// uniform positions inside the box, a position overlapping a placed disk (or a wall)
/// being rejected and drawn again.
fn place_random(cfg: &SpecimenConfig, rng: &mut Rng) -> Result<Placement, ProtocolError> {
    let (w, h) = (cfg.width, cfg.height);
    let area = w * h;
    let solid = (1.0 - cfg.porosity) * area;
    let mut radii = Vec::new();
    if cfg.radius_max == cfg.radius_min {
        let a = std::f64::consts::PI * cfg.radius_min * cfg.radius_min;
        let n = (solid / a).round().max(1.0) as usize;
        radii = vec![cfg.radius_min; n];
    } else {
        let mut sum = 0.0;
        while sum < solid {
            let r = draw_radius(cfg, rng);
            sum += std::f64::consts::PI * r * r;
            radii.push(r);
        }
    }
    let f = cfg.initial_radius_factor;
    for r in radii.iter_mut() {
        *r *= f;
    }
    // Uniform grid of cells at least one placed diameter wide: a disk can only
    // overlap disks in its own and the eight neighbouring cells.
    let rmax = cfg.radius_max * f;
    let cell = 2.0 * rmax;
    let nx = ((w / cell).floor() as usize).max(1);
    let ny = ((h / cell).floor() as usize).max(1);
    let (cw, ch) = (w / nx as f64, h / ny as f64);
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    let mut positions: Vec<[f64; 2]> = Vec::with_capacity(radii.len());
    for (k, &r) in radii.iter().enumerate() {
        let mut attempts = 0u64;
        loop {
            if attempts == cfg.max_attempts {
                return Err(ProtocolError::Placement {
                    placed: k,
                    wanted: radii.len(),
                    attempts,
                });
            }
            attempts += 1;
            let x = rng.range(r, w - r);
            let y = rng.range(r, h - r);
            let (ci, cj) = (
                ((x / cw) as usize).min(nx - 1),
                ((y / ch) as usize).min(ny - 1),
            );
            let mut free = true;
            'cells: for gj in cj.saturating_sub(1)..=(cj + 1).min(ny - 1) {
                for gi in ci.saturating_sub(1)..=(ci + 1).min(nx - 1) {
                    for &o in &grid[gj * nx + gi] {
                        let p = positions[o as usize];
                        let ro = radii[o as usize];
                        let (dx, dy) = (p[0] - x, p[1] - y);
                        if dx * dx + dy * dy < (r + ro) * (r + ro) {
                            free = false;
                            break 'cells;
                        }
                    }
                }
            }
            if free {
                grid[cj * nx + ci].push(k as u32);
                positions.push([x, y]);
                break;
            }
        }
    }
    let n_placed = porosity(&radii, area);
    let expansion = ((1.0 - cfg.porosity) / (1.0 - n_placed)).sqrt();
    Ok(Placement {
        positions,
        radii,
        expansion,
    })
}

/// Rows of sites at spacing `s = 2 r_max (1 + sqrt(2) a)` (`a` the perturbation in
/// radii, so perturbed neighbours never overlap), odd rows shifted by `s / 2`, filling
/// the box with a clearance of `r_max` from the walls; each site is moved by a
/// displacement uniform in `[-a r_max, a r_max]^2` and left empty with probability
/// `vacancies`. Draws per site, in row order: vacancy, then the two displacements,
/// then the radius.
fn place_hexagonal(cfg: &SpecimenConfig, rng: &mut Rng) -> Placement {
    let r = cfg.radius_max;
    let a = cfg.perturbation * r;
    let s = 2.0 * r * (1.0 + std::f64::consts::SQRT_2 * cfg.perturbation);
    let row = s * 3f64.sqrt() / 2.0;
    let mut positions = Vec::new();
    let mut radii = Vec::new();
    let mut j = 0usize;
    loop {
        let y = r + a + j as f64 * row;
        if y > cfg.height - r - a {
            break;
        }
        let shift = if j % 2 == 1 { 0.5 * s } else { 0.0 };
        let mut i = 0usize;
        loop {
            let x = r + a + shift + i as f64 * s;
            if x > cfg.width - r - a {
                break;
            }
            let empty = rng.uniform() < cfg.vacancies;
            let (dx, dy) = (rng.range(-a, a), rng.range(-a, a));
            let radius = draw_radius(cfg, rng);
            if !empty {
                positions.push([x + dx, y + dy]);
                radii.push(radius);
            }
            i += 1;
        }
        j += 1;
    }
    Placement {
        positions,
        radii,
        expansion: 1.0,
    }
}
