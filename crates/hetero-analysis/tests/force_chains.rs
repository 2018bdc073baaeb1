//! Force chains after Peters et al. (2005): column, 60-degree deflection, hairpin, short chains; strong network.

use hetero_analysis::{AnalysisError, Contacts, ForceChainParams, force_chains, strong_network};

/// A hand-built scene: chain particles of radius 0.5 touching along given pairs with a
/// compressive force `f` along each branch, optional wall contacts at chain ends (force
/// along a given inward direction), and 40 unloaded background particles far away so
/// the mean major stress lies well below the loaded particles'.
struct Scene {
    pos: Vec<[f64; 2]>,
    pairs: Vec<[usize; 2]>,
    points: Vec<[f64; 2]>,
    forces: Vec<[f64; 2]>,
    wp: Vec<usize>,
    wpts: Vec<[f64; 2]>,
    wf: Vec<[f64; 2]>,
}

impl Scene {
    fn new(chain: Vec<[f64; 2]>) -> Self {
        let mut pos = chain;
        for k in 0..40 {
            pos.push([100.0 + (k % 8) as f64 * 3.0, 100.0 + (k / 8) as f64 * 3.0]);
        }
        Scene {
            pos,
            pairs: vec![],
            points: vec![],
            forces: vec![],
            wp: vec![],
            wpts: vec![],
            wf: vec![],
        }
    }
    fn link(&mut self, i: usize, j: usize, f: f64) {
        let (dx, dy) = (
            self.pos[j][0] - self.pos[i][0],
            self.pos[j][1] - self.pos[i][1],
        );
        let l = dx.hypot(dy);
        let n = [dx / l, dy / l];
        self.pairs.push([i, j]);
        self.points
            .push([self.pos[i][0] + 0.5 * n[0], self.pos[i][1] + 0.5 * n[1]]);
        self.forces.push([-f * n[0], -f * n[1]]);
    }
    /// Wall contact on particle `p` on the side `-dir`, pushing along `dir`.
    fn wall(&mut self, p: usize, dir: [f64; 2], f: f64) {
        self.wp.push(p);
        self.wpts
            .push([self.pos[p][0] - 0.5 * dir[0], self.pos[p][1] - 0.5 * dir[1]]);
        self.wf.push([f * dir[0], f * dir[1]]);
    }
    fn contacts(&self) -> Contacts<'_> {
        Contacts::new(&self.pairs, &self.points, &self.forces)
            .with_walls(&self.wp, &self.wpts, &self.wf)
    }
    fn radii(&self) -> Vec<f64> {
        vec![0.5; self.pos.len()]
    }
}

#[test]
fn straight_loaded_column_is_one_chain() {
    let n = 8;
    let mut s = Scene::new((0..n).map(|k| [0.0, k as f64]).collect());
    for k in 0..n - 1 {
        s.link(k, k + 1, 10.0);
    }
    s.wall(0, [0.0, 1.0], 10.0);
    s.wall(n - 1, [0.0, -1.0], 10.0);
    let fc = force_chains(
        &s.pos,
        &s.radii(),
        &s.contacts(),
        &ForceChainParams::default(),
    )
    .unwrap();
    assert_eq!(fc.chains.len(), 1);
    let c = &fc.chains[0];
    let mut ids = c.particles.clone();
    // Ordered along the column (either direction).
    if ids[0] != 0 {
        ids.reverse();
    }
    assert_eq!(ids, (0..n).collect::<Vec<_>>());
    assert!((c.length - (n - 1) as f64).abs() < 1e-12);
    assert!((c.orientation - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    assert!((fc.fraction_in_chains - n as f64 / (n + 40) as f64).abs() < 1e-15);
    // Major stress of a column particle: sum r (x) f = -2 * 0.5 * 10 along y over pi/4.
    assert!((fc.major_stress[3] - 10.0 / (std::f64::consts::PI * 0.25)).abs() < 1e-12);
}

/// A column that bends by 60 degrees at one particle: at the bend the major direction is
/// the bisector, 30 degrees from both branches, inside the 45-degree cone.
#[test]
fn sixty_degree_deflection_is_accepted() {
    let t = 150f64.to_radians();
    let mut p = vec![[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]];
    for k in 1..=3 {
        p.push([k as f64 * t.cos(), 2.0 + k as f64 * t.sin()]);
    }
    let mut s = Scene::new(p);
    for k in 0..5 {
        s.link(k, k + 1, 10.0);
    }
    s.wall(0, [0.0, 1.0], 10.0);
    s.wall(5, [-t.cos(), -t.sin()], 10.0);
    let fc = force_chains(
        &s.pos,
        &s.radii(),
        &s.contacts(),
        &ForceChainParams::default(),
    )
    .unwrap();
    assert_eq!(fc.chains.len(), 1, "{:?}", fc.chains);
    assert_eq!(fc.chains[0].particles.len(), 6);
    assert!((fc.major_direction[2] - 120f64.to_radians()).abs() < 1e-12);
    // With a 25-degree cone the 30-degree offset at the bend is rejected: two pieces.
    let narrow = ForceChainParams {
        max_angle_deg: 25.0,
        ..Default::default()
    };
    let fc = force_chains(&s.pos, &s.radii(), &s.contacts(), &narrow).unwrap();
    assert!(fc.chains.iter().all(|c| c.particles.len() < 6));
}

/// Up one column, over a top particle touching both columns, down the other: the walk
/// never turns back on itself, so the two legs are never one chain.
#[test]
fn hairpin_is_rejected() {
    let h = 3f64.sqrt() / 2.0;
    let mut p: Vec<[f64; 2]> = (0..4).map(|k| [0.0, k as f64]).collect();
    p.push([0.5, 3.0 + h]);
    p.extend((0..4).rev().map(|k| [1.0, k as f64]));
    let mut s = Scene::new(p);
    for k in 0..8 {
        s.link(k, k + 1, 10.0);
    }
    s.wall(0, [0.0, 1.0], 10.0);
    s.wall(8, [0.0, 1.0], 10.0);
    let fc = force_chains(
        &s.pos,
        &s.radii(),
        &s.contacts(),
        &ForceChainParams::default(),
    )
    .unwrap();
    assert!(!fc.chains.is_empty());
    for c in &fc.chains {
        let left = c.particles.iter().any(|&q| q < 4);
        let right = c.particles.iter().any(|&q| (5..9).contains(&q));
        assert!(
            !(left && right),
            "a chain spans the hairpin: {:?}",
            c.particles
        );
    }
    // Each leg is a chain of its own.
    assert_eq!(fc.chains.len(), 2);
    assert!(fc.chains.iter().all(|c| c.particles.len() >= 4));
}

#[test]
fn chains_shorter_than_three_are_dropped() {
    // A loaded pair and a loaded triple, far apart.
    let mut s = Scene::new(vec![
        [0.0, 0.0],
        [0.0, 1.0],
        [10.0, 0.0],
        [10.0, 1.0],
        [10.0, 2.0],
    ]);
    s.link(0, 1, 10.0);
    s.wall(0, [0.0, 1.0], 10.0);
    s.wall(1, [0.0, -1.0], 10.0);
    s.link(2, 3, 10.0);
    s.link(3, 4, 10.0);
    s.wall(2, [0.0, 1.0], 10.0);
    s.wall(4, [0.0, -1.0], 10.0);
    let fc = force_chains(
        &s.pos,
        &s.radii(),
        &s.contacts(),
        &ForceChainParams::default(),
    )
    .unwrap();
    assert_eq!(fc.chains.len(), 1);
    assert_eq!(fc.chains[0].particles.len(), 3);
    assert!(fc.candidate[0] && fc.candidate[1] && fc.chain_of[0].is_none());
    let two = ForceChainParams {
        min_particles: 2,
        ..Default::default()
    };
    assert_eq!(
        force_chains(&s.pos, &s.radii(), &s.contacts(), &two)
            .unwrap()
            .chains
            .len(),
        2
    );
}

#[test]
fn strong_network_above_mean_normal_force() {
    let mut s = Scene::new((0..5).map(|k| [0.0, k as f64]).collect());
    for (k, f) in [1.0, 2.0, 3.0, 10.0].into_iter().enumerate() {
        s.link(k, k + 1, f);
    }
    let net = strong_network(&s.pos, &s.contacts()).unwrap();
    assert_eq!(net.normal_force, vec![1.0, 2.0, 3.0, 10.0]);
    assert_eq!(net.mean_normal_force, 4.0);
    assert_eq!(net.strong, vec![false, false, false, true]);
    assert_eq!(net.n_strong, 1);
}

#[test]
fn force_chain_bad_input() {
    let mut s = Scene::new(vec![[0.0, 0.0], [0.0, 1.0]]);
    s.link(0, 1, 1.0);
    let r = s.radii();
    assert!(matches!(
        force_chains(&s.pos, &r[..3], &s.contacts(), &ForceChainParams::default()).unwrap_err(),
        AnalysisError::LengthMismatch {
            argument: "radii",
            ..
        }
    ));
    assert!(matches!(
        force_chains(
            &s.pos,
            &r,
            &s.contacts(),
            &ForceChainParams {
                max_angle_deg: 95.0,
                ..Default::default()
            }
        )
        .unwrap_err(),
        AnalysisError::InvalidParameter {
            argument: "max_angle_deg",
            ..
        }
    ));
    s.pairs[0] = [0, 99];
    assert!(matches!(
        force_chains(&s.pos, &r, &s.contacts(), &ForceChainParams::default()).unwrap_err(),
        AnalysisError::IndexOutOfRange {
            argument: "pairs",
            index: 0,
            value: 99,
            ..
        }
    ));
    let empty = Contacts::default();
    assert!(matches!(
        strong_network(&s.pos, &empty).unwrap_err(),
        AnalysisError::EmptyRegion {
            argument: "pairs",
            ..
        }
    ));
}
