//! The shearing of the biaxial test (SPEC section 2, items 3–5): its damping of its
//! own, the smooth start, the rows by strain and their new columns, and files of
//! format version 1 resuming as they began.

use std::path::{Path, PathBuf};

use dem_core::io::{self, RunFile};
use dem_core::protocol::{
    BOTTOM, Biaxial, BiaxialConfig, COLUMNS, DampingFrame, LEFT, Phase, RIGHT, TOP,
};

/// `examples/small.toml`: 360 disks of the paper's material, 0.15 m x 0.225 m, to 15 %
/// axial strain (under a second in release).
fn small() -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.15;
    cfg.specimen.height = 0.225;
    cfg
}

/// Runs to the start of shearing.
fn to_shear(cfg: BiaxialConfig) -> Biaxial {
    let mut b = Biaxial::new(cfg).unwrap();
    while b.phase() != Phase::Shear {
        b.advance().unwrap();
    }
    b
}

/// The whole specimen's Love–Weber deviator against the platens' over the shearing
/// past 0.5 % axial strain, sampled every 100 steps: the median of `(q_wall -
/// q_box) / q_box`.
fn wall_against_whole_box(cfg: BiaxialConfig, final_strain: f64) -> f64 {
    let mut cfg = cfg;
    cfg.test.final_strain = final_strain;
    let mut b = to_shear(cfg);
    let mut gaps = Vec::new();
    while !b.advance().unwrap().done {
        if !b.simulation().step_count().is_multiple_of(100) || b.axial_strain() < 0.005 {
            continue;
        }
        let w = b.simulation().walls();
        let region = [
            w[LEFT].point[0],
            w[BOTTOM].point[1],
            w[RIGHT].point[0],
            w[TOP].point[1],
        ];
        // Tension positive: compression-positive deviator is -(yy - xx).
        let s = b.simulation().love_weber_stress(region).unwrap();
        let q_box = s[0][0] - s[1][1];
        gaps.push((b.deviator() - q_box) / q_box);
    }
    gaps.sort_by(f64::total_cmp);
    gaps[gaps.len() / 2]
}

#[test]
fn walls_carry_the_specimens_stress_at_the_default_shearing_damping() {
    // In equilibrium the Love–Weber stress of the whole specimen is the platen force
    // over the area exactly; what separates them is body force — local damping of
    // the absolute velocity acting against the mean flow, and inertia. Measured on
    // this specimen to 6 % strain: the default shearing (mean-flow damping 0.1,
    // smooth start, inertial number 1e-4) 0.20 %; at the previous default rate
    // (inertial number 1e-3) and damping 0.7 the mean-flow frame 0.97 % and the
    // absolute velocity of format version 1 files 4.9 %. The bounds (1 % for the default, 2 % for the mean-flow damping at
    // the faster rate, 3 % the old damping must exceed) tell the two frames apart.
    let default = wall_against_whole_box(small(), 0.06);
    let mut fast = small();
    fast.test.inertial_number = 1e-3;
    fast.test.shear_damping = 0.7;
    let mean_flow = wall_against_whole_box(fast.clone(), 0.06);
    fast.test.shear_damping_frame = DampingFrame::Absolute;
    let absolute = wall_against_whole_box(fast, 0.06);
    eprintln!(
        "median (q_wall - q_box) / q_box: default {default:.4}; at I = 1e-3 mean flow \
         {mean_flow:.4}, absolute {absolute:.4}"
    );
    assert!(default.abs() < 0.01, "default shearing: {default}");
    assert!(
        mean_flow.abs() < 0.02,
        "mean-flow damping at I = 1e-3: {mean_flow}"
    );
    assert!(
        absolute > 0.03,
        "the absolute-velocity damping loads the platens: {absolute}"
    );
}

#[test]
fn absolute_damping_reproduces_the_bits_of_format_version_1() {
    // `legacy_shearing` is what a version 1 file resumes with. The figures are the
    // last row of `granhet run examples/small.toml` by granhet 0.1.0 at format
    // version 1 (commit 05981f0, before the shearing had keys of its own), read
    // from its file with h5py as IEEE bits.
    let mut cfg = small();
    // The default rate of that version (a version 1 file stores it explicitly).
    cfg.test.inertial_number = 1e-3;
    cfg.legacy_shearing();
    // Its consolidation's servo cap came from that rate (a file without
    // `test.consolidation_inertial_number` resumes so).
    cfg.legacy_consolidation();
    assert_eq!(cfg.test.shear_damping_frame, DampingFrame::Absolute);
    let mut b = Biaxial::new(cfg).unwrap();
    while !b.advance().unwrap().done {}
    let row = b.row().unwrap();
    let col = |n: &str| row[COLUMNS.iter().position(|c| *c == n).unwrap()];
    assert_eq!(col("step"), 19684.0);
    for (name, bits) in [
        ("q", 0x4110_c336_6d47_6b6c_u64),
        ("volumetric_strain", 0x3fa0_649c_d715_b090),
        ("interior_yy", 0x411f_9fcc_1b6a_f386),
        ("kinetic_energy", 0x3ffd_ed22_659d_548c),
    ] {
        assert_eq!(
            col(name).to_bits(),
            bits,
            "{name}: {} against {}",
            col(name),
            f64::from_bits(bits)
        );
    }
}

#[test]
fn the_consolidated_specimen_does_not_depend_on_the_shearing_rate() {
    // Criterion (b) compares shearing rates on one specimen: the consolidation's servo
    // cap comes from `test.consolidation_inertial_number` (the preset's), not from the
    // shearing's rate, so a tenth or ten times the rate starts shearing from the same
    // bits. With the cap taken from the rate (files written before the key) the
    // specimen differs.
    let state = |cfg: BiaxialConfig| {
        let b = to_shear(cfg);
        (b.simulation().step_count(), b.simulation().positions())
    };
    let base = state(small());
    for inertial in [1e-5, 1e-3] {
        let mut cfg = small();
        cfg.test.inertial_number = inertial;
        assert_eq!(state(cfg.clone()), base, "shearing at I = {inertial}");
        cfg.legacy_consolidation();
        assert_ne!(state(cfg).1, base.1, "consolidated at I = {inertial}");
    }
    let mut cfg = small();
    cfg.test.strain_rate = Some(0.5);
    assert_eq!(state(cfg), base, "an explicit strain rate");
    let mut cfg = small();
    cfg.test.consolidation_inertial_number = 1e-3;
    assert_ne!(state(cfg).1, base.1, "the consolidation's own rate");
}

#[test]
fn a_shearing_without_any_damping_stays_stable() {
    // No local and no viscous damping while shearing: energy leaves only by
    // sliding. The run must reach its strain without an overlap or non-finite
    // error, the lateral servo must still hold the confining stress on the median,
    // and the disks must not fly apart (overlaps stay in the range of the damped run:
    // at most 15 % of d where the damped run has 10.4 %).
    let mut cfg = small();
    cfg.test.shear_damping = 0.0;
    cfg.test.final_strain = 0.05;
    let target = cfg.test.confining_stress;
    let mut b = to_shear(cfg);
    let mut lateral = Vec::new();
    let mut max_overlap = 0.0f64;
    while !b.advance().unwrap().done {
        if b.simulation().step_count().is_multiple_of(50) {
            let s = b.wall_stresses();
            lateral.push(0.5 * (s[2] + s[3]));
            max_overlap = max_overlap.max(b.simulation().stats().max_overlap_ratio / 2.0);
            let ke = b.simulation().stats().kinetic_energy;
            assert!(ke.is_finite(), "kinetic energy {ke}");
        }
    }
    assert!(b.axial_strain() >= 0.05);
    lateral.sort_by(f64::total_cmp);
    let median = lateral[lateral.len() / 2];
    assert!(
        (median / target - 1.0).abs() < 0.01,
        "median lateral {median}"
    );
    assert!(max_overlap < 0.15, "max overlap / d {max_overlap}");
}

#[test]
fn platens_start_smoothly_and_reach_the_rate_at_the_ramp_strain() {
    let cfg = small();
    let ramp = cfg.test.ramp_strain;
    let mut b = to_shear(cfg);
    let h0 = b.reference().unwrap().height;
    let v_full = 0.5 * b.strain_rate() * h0;
    let period = 2.0 * ramp / b.strain_rate();
    // The largest change of speed in one step of the cosine ramp:
    // max |dv/dt| dt = v pi / (2 T) dt.
    let mut last = 0.0f64;
    let mut reached = None;
    let mut first = true;
    while b.axial_strain() < 2.0 * ramp {
        let dt = b.simulation().dt();
        b.advance().unwrap();
        let v = -b.simulation().walls()[TOP].velocity[1];
        let bound = v_full * std::f64::consts::PI / (2.0 * period) * dt * 1.0001;
        if first {
            // The first shearing step starts from rest (the platen speed set at
            // the end of consolidation was zero).
            assert!(v <= bound, "first speed {v} vs step bound {bound}");
            first = false;
        } else {
            assert!(
                (v - last).abs() <= bound,
                "speed jump {} > {bound}",
                v - last
            );
        }
        assert!(v <= v_full * (1.0 + 1e-12));
        if reached.is_none() && v == v_full {
            reached = Some(b.axial_strain());
        }
        last = v;
        assert_eq!(
            b.simulation().walls()[BOTTOM].velocity[1],
            v,
            "the platens move symmetrically"
        );
    }
    // Full speed from the step whose time passes T on; the strain then is the ramp
    // strain, within the strain of one step of the previous speed.
    let at = reached.expect("full speed reached");
    let one_step = v_full * 2.0 / h0 * b.simulation().dt();
    assert!(
        (at - ramp).abs() <= 2.0 * one_step,
        "full speed at {at}, ramp strain {ramp}"
    );
}

#[test]
fn without_a_ramp_the_platens_jump_to_full_speed() {
    let mut cfg = small();
    cfg.test.ramp_strain = 0.0;
    let mut b = to_shear(cfg);
    let v_full = 0.5 * b.strain_rate() * b.reference().unwrap().height;
    b.advance().unwrap();
    assert_eq!(-b.simulation().walls()[TOP].velocity[1], v_full);
}

fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("granhet-shearing-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn rows_by_strain_and_the_new_columns() {
    let mut cfg = small();
    cfg.test.final_strain = 0.02;
    let every = cfg.output.strain_interval;
    let path = temp("rows.h5");
    let (b, w) = io::start(cfg, &path, true).unwrap();
    io::drive(b, w, |_, _| std::ops::ControlFlow::Continue(())).unwrap();
    let f = RunFile::read(&path).unwrap();
    let c = |n: &str| &f.timeseries[n];
    let shear: Vec<usize> = (0..c("phase").len())
        .filter(|&k| c("phase")[k] == Phase::Shear.code() as f64)
        .collect();
    // One row at (the first step past) every multiple of the interval: no gap in
    // strain wider than the interval plus one step's strain (about 1.4e-5 here).
    let e: Vec<f64> = shear.iter().map(|&k| c("axial_strain")[k]).collect();
    let widest = e.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(widest < every * 1.1, "widest strain gap {widest}");
    let multiples = (e.last().unwrap() / every).floor() as usize;
    let by_strain = (1..=multiples)
        .filter(|&k| {
            e.iter()
                .any(|&x| x >= k as f64 * every && x < k as f64 * every + 2e-5)
        })
        .count();
    assert_eq!(by_strain, multiples, "a row at every multiple of {every}");
    for &k in &shear {
        assert!(c("q_interior")[k].is_finite());
        let zm = c("mechanical_coordination")[k];
        // Without rattlers the packing is at least isostatic-ish (frictional disks
        // jam at Z >= 3) and never above the hexagonal 6 by much (walls count once).
        assert!((3.0..6.5).contains(&zm), "mechanical coordination {zm}");
        assert!(
            zm >= c("coordination")[k],
            "rattlers only lower the plain figure"
        );
        let (mean, max) = (c("overlap_mean")[k], c("overlap_max")[k]);
        assert!(
            0.0 < mean && mean <= max && max < 0.2,
            "overlaps {mean} {max}"
        );
        let n = c("porosity")[k];
        // The solid area over the box: disks overlapping each other and the walls
        // put it a little below the generation's 0.16 after consolidation.
        assert!((0.03..0.16).contains(&n), "porosity {n}");
    }
    std::fs::remove_file(&path).ok();
}

#[test]
fn porosity_and_overlap_columns_match_their_definitions() {
    let mut b = to_shear(small());
    b.advance().unwrap();
    let row = b.row().unwrap();
    let col = |n: &str| row[COLUMNS.iter().position(|c| *c == n).unwrap()];
    let sim = b.simulation();
    let (w, h) = b.size();
    let solid: f64 = sim
        .radii()
        .iter()
        .map(|r| std::f64::consts::PI * r * r)
        .sum();
    assert_eq!(col("porosity"), 1.0 - solid / (w * h));
    let radii = sim.radii();
    let contacts = sim.contacts();
    let ratios: Vec<f64> = contacts
        .iter()
        .map(|c| {
            let ri = radii[c.i as usize];
            let d = match c.j {
                dem_core::Partner::Particle(j) => ri + radii[j as usize],
                dem_core::Partner::Wall(_) => 2.0 * ri,
            };
            c.overlap / d
        })
        .collect();
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let max = ratios.iter().copied().fold(0.0, f64::max);
    assert!((col("overlap_mean") - mean).abs() <= 1e-15 * mean);
    assert_eq!(col("overlap_max"), max);
    // The interior deviator: sigma_yy of the full-width slice less 3 d at each
    // platen, minus sigma_xx of the full-height slice less 3 d at each lateral wall.
    let w = sim.walls();
    let m = 3.0 * 2.0 * 0.005;
    let axial = sim
        .love_weber_stress([
            w[LEFT].point[0],
            w[BOTTOM].point[1] + m,
            w[RIGHT].point[0],
            w[TOP].point[1] - m,
        ])
        .unwrap();
    let lateral = sim
        .love_weber_stress([
            w[LEFT].point[0] + m,
            w[BOTTOM].point[1],
            w[RIGHT].point[0] - m,
            w[TOP].point[1],
        ])
        .unwrap();
    let qi = lateral[0][0] - axial[1][1];
    assert!(
        (col("q_interior") - qi).abs() <= 1e-9 * qi.abs(),
        "{} vs {qi}",
        col("q_interior")
    );
    assert_eq!(col("q_interior"), b.interior_deviator().unwrap());
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

#[test]
fn a_format_version_1_file_resumes_as_it_began() {
    // tests/data/format_v1_tiny.h5.part is what granhet 0.1.0 at format version 1
    // (commit 05981f0) left of `granhet run tests/data/format_v1_tiny.toml` when it
    // stopped after its checkpoint at step 4000, in the shearing (its checkpoints
    // at steps 0 and 4000, the rows and snapshots of the whole run, which resume
    // cuts back). The uninterrupted run by that version ended at step 5681 with the
    // last-row bits below; the file resumed by this version must end with them.
    let part = temp("v1.h5.part");
    std::fs::copy(fixture("format_v1_tiny.h5.part"), &part).unwrap();
    let (b, w) = io::reopen(&part).unwrap();
    assert_eq!(w.format_version(), 1);
    assert_eq!(b.config().test.shear_damping_frame, DampingFrame::Absolute);
    assert_eq!(b.config().test.ramp_strain, 0.0);
    assert_eq!(b.phase(), Phase::Shear);
    assert_eq!(b.simulation().step_count(), 4000);
    io::drive(b, w, |_, _| std::ops::ControlFlow::Continue(())).unwrap();
    let done = temp("v1.h5");
    let f = RunFile::read(&done).unwrap();
    let last = |n: &str| *f.timeseries[n].last().unwrap();
    assert_eq!(last("step"), 5681.0);
    for (name, bits) in [
        ("q", 0x40fe_1d89_95f5_a448_u64),
        ("volumetric_strain", 0x3f8d_90e2_b452_4400),
        ("interior_yy", 0x411a_1fd1_886d_2a41),
        ("kinetic_energy", 0x3f77_aeeb_0e13_0e48),
    ] {
        assert_eq!(last(name).to_bits(), bits, "{name}: {}", last(name));
    }
    // The columns version 1 did not record read as NaN before the resume and are
    // recorded after it.
    let qi = &f.timeseries["q_interior"];
    let steps = &f.timeseries["step"];
    for k in 0..qi.len() {
        assert_eq!(
            qi[k].is_nan(),
            steps[k] <= 4000.0,
            "row {k} at step {}",
            steps[k]
        );
    }
    std::fs::remove_file(&done).ok();
    std::fs::remove_file(io::sidecar_path(&done)).ok();
}

#[test]
fn viscous_damping_that_would_drive_the_servo_unstable_is_refused() {
    // The servo's loop gain against its wall's viscous force is
    // alpha m gamma_n / (1.5 kn dt): 5e6 gives about 5 on this specimen (the paper's
    // specimen at 5e6 ran on with every force finite, the lateral stress 365 % off
    // and q negative). The shearing refuses it at its start, naming the key.
    let mut cfg = small();
    cfg.test.shear_viscous_damping = 5e6;
    cfg.test.final_strain = 0.01;
    let mut b = Biaxial::new(cfg).unwrap();
    let err = loop {
        match b.advance() {
            Ok(p) => assert!(!p.done, "the run finished"),
            Err(e) => break e,
        }
    };
    let text = err.to_string();
    assert!(text.contains("test.shear_viscous_damping"), "{text}");
    assert!(text.contains("loop gain"), "{text}");
    assert_eq!(b.phase(), Phase::Equilibrate);
    // 4e5 (gain about 0.4) is accepted and the shearing holds the lateral stress.
    let mut cfg = small();
    cfg.test.shear_viscous_damping = 4e5;
    cfg.test.final_strain = 0.01;
    let target = cfg.test.confining_stress;
    let mut b = Biaxial::new(cfg).unwrap();
    while !b.advance().unwrap().done {}
    let s = b.wall_stresses();
    let lateral = 0.5 * (s[2] + s[3]);
    assert!((lateral / target - 1.0).abs() < 0.02, "lateral {lateral}");
}
