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
        SpecimenKind::Given => Err(ProtocolError::InvalidParameter {
            field: "specimen.kind",
            value: "\"given\"".into(),
            reason: "a given specimen's disks come from the caller: Biaxial::with_packing, pygranhet.biaxial(specimen=...) or granhet run --specimen FILE",
        }),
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

/// Takes the caller's packing as the specimen (kind `given`): checks it, moves it so
/// that its box's lower-left corner is the origin, and fills `cfg`'s kind, box size,
/// radius range and porosity from it. `bounds` is the box `[[xmin, ymin], [xmax,
/// ymax]]` the walls are put on (m); without it, the disks' own bounding box
/// `[min(x - r), max(x + r)]` (every disk then touches nothing but its neighbours and
/// at most the walls it reaches). Disks keep their order (their ids).
///
/// Refused, naming the input: unequal lengths or no disk; a radius not positive and
/// finite; a position not finite; a box not finite or empty; a centre outside the
/// box; two disks whose overlap reaches `overlap_limit` of the smaller radius (the
/// engine's own stop, [`crate::scene::Limits::max_overlap_ratio`]).
pub fn take_given(
    cfg: &mut SpecimenConfig,
    positions: &[[f64; 2]],
    radii: &[f64],
    bounds: Option<[[f64; 2]; 2]>,
    overlap_limit: f64,
) -> Result<Placement, ProtocolError> {
    let bad = |field: &'static str, value: String, reason: &'static str| {
        Err(ProtocolError::InvalidParameter {
            field,
            value,
            reason,
        })
    };
    if positions.len() != radii.len() || radii.is_empty() {
        return bad(
            "specimen.positions",
            format!("{} positions, {} radii", positions.len(), radii.len()),
            "a given specimen needs one radius per position and at least one disk",
        );
    }
    if let Some(k) = radii.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
        return bad(
            "specimen.radii",
            format!("radii[{k}] = {}", radii[k]),
            "radii must be positive and finite",
        );
    }
    if let Some(k) = positions
        .iter()
        .position(|p| !p.iter().all(|v| v.is_finite()))
    {
        return bad(
            "specimen.positions",
            format!("positions[{k}] = {:?}", positions[k]),
            "positions must be finite",
        );
    }
    let box_ = bounds.unwrap_or_else(|| {
        let mut b = [[f64::INFINITY; 2], [f64::NEG_INFINITY; 2]];
        for (p, r) in positions.iter().zip(radii) {
            for a in 0..2 {
                b[0][a] = b[0][a].min(p[a] - r);
                b[1][a] = b[1][a].max(p[a] + r);
            }
        }
        b
    });
    let [lo, hi] = box_;
    if !(lo.iter().chain(&hi).all(|v| v.is_finite()) && hi[0] > lo[0] && hi[1] > lo[1]) {
        return bad(
            "specimen.box",
            format!("{box_:?}"),
            "the box must be finite, with xmax > xmin and ymax > ymin",
        );
    }
    if let Some(k) = positions
        .iter()
        .position(|p| !(p[0] > lo[0] && p[0] < hi[0] && p[1] > lo[1] && p[1] < hi[1]))
    {
        return bad(
            "specimen.positions",
            format!(
                "positions[{k}] = {:?} outside the box {box_:?}",
                positions[k]
            ),
            "every centre must lie inside the box the walls are put on",
        );
    }
    let moved: Vec<[f64; 2]> = positions
        .iter()
        .map(|p| [p[0] - lo[0], p[1] - lo[1]])
        .collect();
    let (w, h) = (hi[0] - lo[0], hi[1] - lo[1]);
    let rmax = radii.iter().copied().fold(0.0, f64::max);
    if let Some((i, j, ratio)) = deepest_overlap(&moved, radii, w, h, rmax, overlap_limit) {
        return Err(ProtocolError::InvalidParameter {
            field: "specimen.positions",
            value: format!("disks {i} and {j} overlap by {ratio:.3} of the smaller radius"),
            reason: "no two given disks may overlap by the engine's limit (limits.max_overlap_ratio) or more",
        });
    }
    cfg.kind = SpecimenKind::Given;
    cfg.width = w;
    cfg.height = h;
    cfg.radius_min = radii.iter().copied().fold(f64::INFINITY, f64::min);
    cfg.radius_max = rmax;
    cfg.porosity = porosity(radii, w * h);
    Ok(Placement {
        positions: moved,
        radii: radii.to_vec(),
        expansion: 1.0,
    })
}

/// The first pair (in the order of the first disk, then the second) whose overlap is
/// at least `limit` of the smaller radius, on a grid of cells of the largest diameter.
fn deepest_overlap(
    pos: &[[f64; 2]],
    radii: &[f64],
    w: f64,
    h: f64,
    rmax: f64,
    limit: f64,
) -> Option<(usize, usize, f64)> {
    let cell = 2.0 * rmax;
    // At most about one cell per disk along each axis keeps a sparse packing's grid
    // small; a cell never narrower than a diameter keeps the 3 x 3 search complete.
    let cap = (pos.len() as f64).sqrt().ceil().max(1.0) * 4.0;
    let nx = ((w / cell).floor().clamp(1.0, cap)) as usize;
    let ny = ((h / cell).floor().clamp(1.0, cap)) as usize;
    let (cw, ch) = (w / nx as f64, h / ny as f64);
    let at = |p: [f64; 2]| {
        (
            ((p[0] / cw) as usize).min(nx - 1),
            ((p[1] / ch) as usize).min(ny - 1),
        )
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); nx * ny];
    for (k, &p) in pos.iter().enumerate() {
        let (i, j) = at(p);
        grid[j * nx + i].push(k as u32);
    }
    for (a, &p) in pos.iter().enumerate() {
        let (ci, cj) = at(p);
        let mut worst: Option<(usize, f64)> = None;
        for gj in cj.saturating_sub(1)..=(cj + 1).min(ny - 1) {
            for gi in ci.saturating_sub(1)..=(ci + 1).min(nx - 1) {
                for &b in &grid[gj * nx + gi] {
                    let b = b as usize;
                    if b <= a {
                        continue;
                    }
                    let q = pos[b];
                    let d = (q[0] - p[0]).hypot(q[1] - p[1]);
                    let ratio = (radii[a] + radii[b] - d) / radii[a].min(radii[b]);
                    if ratio >= limit && worst.is_none_or(|(c, _)| b < c) {
                        worst = Some((b, ratio));
                    }
                }
            }
        }
        if let Some((b, ratio)) = worst {
            return Some((a, b, ratio));
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every pair by brute force: the first (in the order of the first disk, then the
    /// second) at `limit` or more.
    fn brute(pos: &[[f64; 2]], radii: &[f64], limit: f64) -> Option<(usize, usize)> {
        for a in 0..pos.len() {
            for b in a + 1..pos.len() {
                let d = (pos[b][0] - pos[a][0]).hypot(pos[b][1] - pos[a][1]);
                if (radii[a] + radii[b] - d) / radii[a].min(radii[b]) >= limit {
                    return Some((a, b));
                }
            }
        }
        None
    }

    #[test]
    fn the_grid_finds_the_pair_brute_force_finds() {
        let mut rng = Rng::new(7);
        // Dense and sparse (the sparse one caps the grid: cells wider than a diameter).
        for (n, w) in [(300, 0.1), (40, 2.0), (2, 0.02)] {
            for limit in [0.05, 0.3, 1.0] {
                let pos: Vec<[f64; 2]> = (0..n)
                    .map(|_| [rng.range(0.0, w), rng.range(0.0, w)])
                    .collect();
                let radii: Vec<f64> = (0..n).map(|_| rng.range(0.002, 0.004)).collect();
                let rmax = radii.iter().copied().fold(0.0, f64::max);
                let got = deepest_overlap(&pos, &radii, w, w, rmax, limit).map(|(a, b, _)| (a, b));
                assert_eq!(
                    got,
                    brute(&pos, &radii, limit),
                    "n {n}, w {w}, limit {limit}"
                );
            }
        }
    }

    #[test]
    fn a_given_packing_fills_the_keys_and_is_moved_to_the_origin() {
        let mut cfg = SpecimenConfig::default();
        let pos = [[1.01, 2.01], [1.03, 2.01]];
        let radii = [0.01, 0.005];
        let p = take_given(&mut cfg, &pos, &radii, None, 1.0).unwrap();
        assert_eq!(cfg.kind, SpecimenKind::Given);
        assert_eq!((cfg.radius_min, cfg.radius_max), (0.005, 0.01));
        // The bounding box [1.0, 1.035] x [2.0, 2.02].
        assert!((cfg.width - 0.035).abs() < 1e-12 && (cfg.height - 0.02).abs() < 1e-12);
        assert!((p.positions[0][0] - 0.01).abs() < 1e-12);
        assert!((p.positions[1][1] - 0.01).abs() < 1e-12);
        assert_eq!(cfg.porosity, porosity(&radii, cfg.width * cfg.height));
        let err = |pos: &[[f64; 2]], radii: &[f64], b: Option<[[f64; 2]; 2]>| {
            take_given(&mut SpecimenConfig::default(), pos, radii, b, 1.0)
                .unwrap_err()
                .to_string()
        };
        assert!(err(&pos, &radii[..1], None).contains("1 radii"));
        assert!(err(&[], &[], None).contains("at least one disk"));
        assert!(err(&pos, &[0.01, f64::NAN], None).contains("radii[1]"));
        assert!(err(&[[f64::INFINITY, 0.0]], &[0.1], None).contains("positions[0]"));
        let boxed = Some([[1.02, 2.0], [1.1, 2.1]]);
        assert!(err(&pos, &radii, boxed).contains("positions[0]"));
        assert!(err(&pos, &radii, Some([[0.0, 0.0], [0.0, 1.0]])).contains("specimen.box"));
        let on_top = [[0.5, 0.5], [0.5, 0.5]];
        assert!(err(&on_top, &radii, None).contains("disks 0 and 1 overlap by 3.000"));
    }
}
