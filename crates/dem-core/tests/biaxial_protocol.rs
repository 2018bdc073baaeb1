//! The biaxial experiment on small specimens (SPEC section 2; issue "specimens and
//! the biaxial test"): generation reaches its porosity and equilibrium, consolidation
//! reaches the confining stress with wall and interior stresses in agreement, and the
//! lateral servo holds the confining stress during shearing.

use dem_core::protocol::{
    Biaxial, BiaxialConfig, COLUMNS, Phase, Row, SpecimenKind, porosity, take_given,
};

/// A specimen of about 640 disks of the paper's material (0.2 m x 0.3 m), sheared
/// to 4 % axial strain: a few seconds.
fn small() -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.2;
    cfg.specimen.height = 0.3;
    cfg.test.final_strain = 0.04;
    cfg
}

fn col(name: &str) -> usize {
    COLUMNS.iter().position(|c| *c == name).unwrap()
}

/// Runs until `stop` holds after a step; returns the rows of every step.
fn run_until(b: &mut Biaxial, mut stop: impl FnMut(&Biaxial) -> bool) -> Vec<Row> {
    let mut rows = Vec::new();
    loop {
        let p = b.advance().unwrap();
        rows.push(b.row().unwrap());
        if p.done || stop(b) {
            return rows;
        }
    }
}

#[test]
fn generation_reaches_porosity_and_equilibrium() {
    let cfg = small();
    let mut b = Biaxial::new(cfg.clone()).unwrap();
    run_until(&mut b, |b| b.phase() == Phase::Consolidate);
    let sim = b.simulation();
    let area = cfg.specimen.width * cfg.specimen.height;
    let n = porosity(&sim.radii(), area);
    // The issue's tolerance: within 0.5 % of the target (relative). The walls do not
    // move before consolidation, so only the rounding of the disk count remains.
    assert!(
        (n - cfg.specimen.porosity).abs() <= 0.005 * cfg.specimen.porosity,
        "porosity {n} vs target {}",
        cfg.specimen.porosity
    );
    let st = sim.stats();
    let ratio = st.unbalanced_force_ratio(sim.len());
    assert!(
        ratio < cfg.specimen.equilibrium_ratio,
        "unbalanced ratio {ratio}"
    );
    // Overlaps of an equilibrated packing at tens of kPa are about 1 % of a radius
    // (Hertz: delta/r ~ 0.1 (p / 300 kPa)^(2/3)); 5 % bounds them with room.
    assert!(
        st.max_overlap_ratio < 0.05,
        "max overlap {}",
        st.max_overlap_ratio
    );
    // Radii were expanded uniformly from the placement.
    let r = sim.radii();
    assert!(r.iter().all(|&x| (x / r[0] - 1.0).abs() < 1e-12));
}

#[test]
fn consolidation_reaches_confining_stress_and_interior_agrees() {
    // The interior stress is a sample mean of particle stresses that fluctuate
    // strongly in a force-chain network (coefficient of variation about 0.5), so it
    // differs from the wall stress by a sampling error. Its complement is what
    // matters: the whole-box Love–Weber stress equals the wall stress exactly in
    // equilibrium, so the interior deviates by the strip's fluctuation times
    // strip area / interior area. About 1480 disks with a margin of 0.05 (1.5
    // diameters, the layered packing next to the walls; 19 % of the area, some 280
    // disks) give 0.5 / sqrt(280) * 0.19 / 0.81 = 0.7 %, safely inside the issue's
    // 2 %. (The default margin 0.1 with 640 disks gives about 2 %: too close.)
    let mut cfg = small();
    cfg.test.interior_margin = Some(0.05);
    cfg.specimen.width = 0.3;
    cfg.specimen.height = 0.45;
    let target = cfg.test.confining_stress;
    let mut b = Biaxial::new(cfg).unwrap();
    run_until(&mut b, |b| b.phase() == Phase::Shear);
    // The issue's bounds: walls within 1 % of 300 kPa ...
    let s = b.wall_stresses();
    for (k, v) in s.iter().enumerate() {
        assert!((v - target).abs() < 0.01 * target, "wall {k}: {v} Pa");
    }
    // ... the interior Love–Weber stress within 2 % of the wall stresses ...
    let li = b.interior_stress().unwrap();
    let (sa, sl) = (0.5 * (s[0] + s[1]), 0.5 * (s[2] + s[3]));
    assert!(
        (li[1][1] - sa).abs() < 0.02 * sa,
        "interior yy {} vs {sa}",
        li[1][1]
    );
    assert!(
        (li[0][0] - sl).abs() < 0.02 * sl,
        "interior xx {} vs {sl}",
        li[0][0]
    );
    // ... and symmetric within 1 % of the mean stress.
    let p = 0.5 * (li[0][0] + li[1][1]);
    assert!((li[0][1] - li[1][0]).abs() < 0.01 * p, "asymmetry {li:?}");
    // The whole-box Love–Weber stress equals the wall stresses much more closely:
    // they are the same force balance (0.5 %, the servo's residual motion).
    let w = b.simulation().walls();
    let region = [w[2].point[0], w[0].point[1], w[3].point[0], w[1].point[1]];
    let whole = b.simulation().love_weber_stress(region).unwrap();
    assert!((-whole[1][1] - sa).abs() < 0.005 * sa, "{whole:?} vs {sa}");
    assert!((-whole[0][0] - sl).abs() < 0.005 * sl, "{whole:?} vs {sl}");
}

#[test]
fn lateral_servo_holds_confining_stress_during_shear() {
    let cfg = small();
    let target = cfg.test.confining_stress;
    let final_strain = cfg.test.final_strain;
    let mut b = Biaxial::new(cfg).unwrap();
    let rows = run_until(&mut b, |_| false);
    assert_eq!(b.phase(), Phase::Done);
    let (ph, ea, sl, q) = (
        col("phase"),
        col("axial_strain"),
        col("sigma_lateral"),
        col("q"),
    );
    let shear: Vec<_> = rows
        .iter()
        .filter(|r| r[ph] == Phase::Shear.code() as f64 && r[ea] > 0.002)
        .collect();
    assert!(shear.len() > 100);
    for r in &shear {
        assert!(
            (r[sl] - target).abs() < 0.02 * target,
            "lateral stress {} at axial strain {}",
            r[sl],
            r[ea]
        );
    }
    // The specimen reached the final strain and carries a deviator.
    let last = rows.last().unwrap();
    assert!(last[ea] >= final_strain && last[ea] < final_strain + 1e-3);
    assert!(shear.iter().map(|r| r[q]).fold(0.0, f64::max) > 0.1 * target);
}

/// Mean signed and largest lateral stress deviation, relative to the target,
/// after the first 0.2 % of axial strain.
fn lateral_deviation(integral_steps: f64) -> (f64, f64) {
    let mut cfg = small();
    cfg.test.servo_integral_steps = integral_steps;
    let target = cfg.test.confining_stress;
    let mut b = Biaxial::new(cfg).unwrap();
    let rows = run_until(&mut b, |_| false);
    let (ph, ea, sl) = (col("phase"), col("axial_strain"), col("sigma_lateral"));
    let d: Vec<f64> = rows
        .iter()
        .filter(|r| r[ph] == Phase::Shear.code() as f64 && r[ea] > 0.002)
        .map(|r| r[sl] / target - 1.0)
        .collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    (mean, d.iter().fold(0.0, |m: f64, x| m.max(x.abs())))
}

#[test]
fn integral_servo_term_removes_the_lag_of_the_proportional_law() {
    // SPEC's proportional law follows a dilating specimen only through a standing
    // excess of lateral stress (the wall backs off at `G * error`); the integral
    // term takes that speed over. The small specimen dilates slowly, so the
    // proportional lag is small, but it is one-signed and the integral term must
    // shrink it at least threefold (the full paper specimen: 2.5 % to 0.06 %).
    let (p_mean, p_max) = lateral_deviation(0.0);
    let (pi_mean, pi_max) = lateral_deviation(200.0);
    eprintln!("lateral deviation, proportional: mean {p_mean:.2e} max {p_max:.2e}");
    eprintln!("lateral deviation, with integral: mean {pi_mean:.2e} max {pi_max:.2e}");
    assert!(
        p_mean > 0.0,
        "the proportional law lags behind dilation: {p_mean}"
    );
    assert!(pi_mean.abs() < p_mean / 3.0, "{pi_mean} vs {p_mean}");
    assert!(pi_max < 0.02, "{pi_max}");
}

#[test]
fn hexagonal_family_is_regular_and_seeded() {
    let mut cfg = small();
    cfg.specimen.kind = SpecimenKind::Hexagonal;
    cfg.specimen.perturbation = 0.1;
    cfg.specimen.vacancies = 0.05;
    let a = Biaxial::new(cfg.clone()).unwrap();
    let b = Biaxial::new(cfg.clone()).unwrap();
    assert_eq!(a.simulation().positions(), b.simulation().positions());
    cfg.seed = 2;
    let c = Biaxial::new(cfg.clone()).unwrap();
    assert_ne!(a.simulation().positions(), c.simulation().positions());
    // Perturbed sites never overlap (the spacing leaves room for the displacement).
    let mut a = a;
    a.advance().unwrap();
    assert_eq!(a.simulation().stats().max_overlap_ratio, 0.0);
    assert_eq!(a.simulation().stats().contacts, 0);
    // About 5 % of the sites are empty: the full lattice has rows of 0.2 / (2 r s)
    // sites; binomial spread of 640 sites at p = 0.05 is 5.5, allow 4 sigma.
    cfg.specimen.vacancies = 0.0;
    let full = Biaxial::new(cfg).unwrap().simulation().len() as f64;
    let kept = a.simulation().len() as f64;
    assert!((kept - 0.95 * full).abs() < 4.0 * (full * 0.05 * 0.95f64).sqrt() + 1.0);
}

#[test]
fn hexagonal_specimen_runs_through_the_test() {
    // A lattice is placed with gaps between its sites: nothing touches and nothing
    // moves, so the generation's contact-force ratio has nothing to measure. The
    // settling must still end (it used to cycle until `test.max_phase_steps`), and
    // the servos then consolidate the lattice and the test runs to its end.
    let mut cfg = small();
    cfg.specimen.kind = SpecimenKind::Hexagonal;
    cfg.specimen.width = 0.1;
    cfg.specimen.height = 0.15;
    cfg.specimen.perturbation = 0.1;
    cfg.test.final_strain = 0.01;
    cfg.test.max_phase_steps = 50_000;
    let target = cfg.test.confining_stress;
    let mut b = Biaxial::new(cfg.clone()).unwrap();
    run_until(&mut b, |b| b.phase() == Phase::Consolidate);
    assert!(b.simulation().step_count() <= cfg.test.check_interval);
    run_until(&mut b, |b| b.phase() == Phase::Shear);
    for (k, v) in b.wall_stresses().iter().enumerate() {
        assert!(
            (v - target).abs() <= cfg.test.stress_tolerance * target,
            "wall {k}: {v}"
        );
    }
    run_until(&mut b, |_| false);
    assert!(b.is_done());
    assert!(b.axial_strain() >= cfg.test.final_strain);
}

#[test]
fn a_given_packing_runs_as_the_same_generated_one_bit_for_bit() {
    // A perturbed lattice with vacancies, drawn by the engine and handed back as the
    // caller's packing: the settling, consolidation and shearing see the same disks at
    // rest, so every row is the same bits. Equal disks: a given packing's radius range
    // (and so its length scale, the skin and the interior margins) is the one its
    // disks have, where a generated one's is the range they were drawn from.
    let mut cfg = small();
    cfg.specimen.kind = SpecimenKind::Hexagonal;
    cfg.specimen.width = 0.08;
    cfg.specimen.height = 0.12;
    cfg.specimen.perturbation = 0.1;
    cfg.specimen.vacancies = 0.05;
    cfg.test.final_strain = 0.003;
    let placed = dem_core::protocol::place(&cfg.specimen, &mut dem_core::rng::Rng::new(cfg.seed))
        .expect("a lattice");
    let mut given = cfg.clone();
    let limit = dem_core::scene::Limits::default().max_overlap_ratio;
    let bounds = [[0.0, 0.0], [cfg.specimen.width, cfg.specimen.height]];
    let p = take_given(
        &mut given.specimen,
        &placed.positions,
        &placed.radii,
        Some(bounds),
        limit,
    )
    .unwrap();
    assert_eq!(given.specimen.kind, SpecimenKind::Given);
    assert_eq!(given.specimen.width, cfg.specimen.width);
    assert_eq!(given.specimen.radius_max, cfg.specimen.radius_max);
    let mut a = Biaxial::new(cfg).unwrap();
    let mut b = Biaxial::with_packing(given, p).unwrap();
    let ra = run_until(&mut a, |_| false);
    let rb = run_until(&mut b, |_| false);
    assert!(b.is_done() && ra.len() == rb.len());
    for (k, (x, y)) in ra.iter().zip(&rb).enumerate() {
        for c in 0..COLUMNS.len() {
            assert!(
                x[c].to_bits() == y[c].to_bits(),
                "row {k}, column {}: {} against {}",
                COLUMNS[c],
                x[c],
                y[c]
            );
        }
    }
}

/// A scene file choosing the linear model with its dashpots and rolling resistance
/// runs through the biaxial test: the keys reach the engine (its state says so), the
/// servos consolidate to the confining stress and the test reaches its strain with
/// rolling resistance holding torque at the contacts. Keys of the other model are
/// refused by name.
#[test]
fn a_linear_rolling_scene_runs_through_the_test() {
    let text = r#"
        [specimen]
        kind = "hexagonal"
        width = 0.1
        height = 0.15
        perturbation = 0.1
        [material]
        model = "linear"
        kn = 5e7
        ks = 2e7
        normal_damping_ratio = 0.05
        [material.rolling]
        stiffness = 2e6
        friction = 0.1
        [test]
        final_strain = 0.01
        max_phase_steps = 400000
    "#;
    let cfg = dem_core::io::parse_scene(text, "linear-rolling").unwrap();
    let target = cfg.test.confining_stress;
    let tolerance = cfg.test.stress_tolerance;
    let mut b = Biaxial::new(cfg).unwrap();
    let state = b.simulation().state();
    assert_eq!(state.contact_model, dem_core::ContactModel::Linear);
    assert_eq!((state.law.normal_ratio, state.law.shear_ratio), (0.05, 0.0));
    assert_eq!(
        state.law.rolling.map(|r| (r.stiffness, r.friction)),
        Some((2e6, 0.1))
    );
    run_until(&mut b, |b| b.phase() == Phase::Shear);
    for (k, v) in b.wall_stresses().iter().enumerate() {
        assert!((v - target).abs() <= tolerance * target, "wall {k}: {v}");
    }
    run_until(&mut b, |_| false);
    assert!(b.is_done());
    let lists = b.simulation().state().lists;
    assert!(lists.pair_rolling.iter().any(|&x| x != 0.0));
    let bad = text.replace("normal_damping_ratio = 0.05", "viscous_damping = 1.0");
    // Hertz's viscous damping under the linear model: refused when the scene is
    // read, by its key and line.
    match dem_core::io::parse_scene(&bad, "bad") {
        Err(dem_core::io::IoError::Scene { key, line, .. }) => {
            assert_eq!(key.as_deref(), Some("material.viscous_damping"));
            assert_eq!(
                line,
                bad.lines()
                    .position(|l| l.trim_start().starts_with("viscous_damping"))
                    .map(|i| i + 1)
            );
        }
        other => panic!("{other:?}"),
    }
}
