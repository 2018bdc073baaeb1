//! Checkpoints: a simulation or an experiment rebuilt from its state continues bit
//! for bit as the original, through the in-memory state, its named arrays and the
//! HDF5 file.

mod common;

use std::collections::BTreeMap;

use common::bits;
use dem_core::io::state::{Values, from_arrays, to_arrays};
use dem_core::io::{RunFile, RunWriter, scene_to_toml};
use dem_core::protocol::{Biaxial, BiaxialConfig, Phase, ProtocolState};
use dem_core::{Simulation, Wall};

fn small() -> BiaxialConfig {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.15;
    cfg.specimen.height = 0.225;
    cfg.test.final_strain = 0.02;
    cfg
}

fn by_name(s: &ProtocolState) -> BTreeMap<String, Values> {
    to_arrays(s)
        .into_iter()
        .map(|a| (a.name.to_string(), a.values))
        .collect()
}

fn advance(b: &mut Biaxial, steps: u64) {
    for _ in 0..steps {
        b.advance().unwrap();
    }
}

#[test]
fn simulation_state_round_trip_continues_bitwise() {
    // A frictional, rotating packing settling in a box: histories, spins, walls.
    let mut rng = dem_core::rng::Rng::new(3);
    let mut positions = Vec::new();
    for j in 0..20 {
        for i in 0..20 {
            positions.push([
                0.011 * i as f64 + 0.006 + rng.range(-5e-4, 5e-4),
                0.0105 * j as f64 + 0.006,
            ]);
        }
    }
    let n = positions.len();
    let mut scene = dem_core::Scene::new(positions, vec![0.005; n]);
    scene.velocities = (0..n)
        .map(|_| [rng.range(-0.2, 0.2), rng.range(-0.2, 0.2)])
        .collect();
    scene.walls = Wall::rectangle(0.0, 0.0, 0.225, 0.22).to_vec();
    scene.gravity = [0.0, -9.81];
    scene.walls[1].velocity = [0.0, -0.05];
    let mut a = Simulation::new(scene).unwrap();
    a.run(3000).unwrap();
    let mut b = Simulation::from_state(a.state()).unwrap();
    assert_eq!(a.state(), b.state());
    a.run(2000).unwrap();
    b.run(2000).unwrap();
    let (sa, sb) = (a.state(), b.state());
    assert!(sa.lists.pair_history.iter().any(|h| *h != [0.0, 0.0]));
    let eq = |x: &[[f64; 2]], y: &[[f64; 2]]| {
        x.iter()
            .zip(y)
            .all(|(p, q)| p[0].to_bits() == q[0].to_bits() && p[1].to_bits() == q[1].to_bits())
    };
    assert!(eq(&sa.pos, &sb.pos) && eq(&sa.vel, &sb.vel));
    assert!(eq(&sa.lists.pair_history, &sb.lists.pair_history));
    assert_eq!(sa, sb);
}

#[test]
fn protocol_state_arrays_round_trip_exactly() {
    let mut b = Biaxial::new(small()).unwrap();
    advance(&mut b, 1500);
    let s = b.state();
    let back = from_arrays(by_name(&s)).unwrap();
    assert_eq!(bits(&s), bits(&back));
    assert_eq!(s, back);
    // A missing array is an error naming it.
    let mut m = by_name(&s);
    m.remove("pair_history");
    let e = from_arrays(m).unwrap_err().to_string();
    assert!(e.contains("pair_history"), "{e}");
}

#[test]
fn experiment_resumed_from_file_equals_uninterrupted() {
    let granhet = resumed_from_file_equals_uninterrupted(small(), "granhet");
    // The LAMMPS contact convention as a scene key: it parses, runs, differs from the
    // default and resumes to its own bits (its checkpoints carry the convention).
    let mut cfg = dem_core::io::parse_scene(
        "[specimen]\nwidth = 0.15\nheight = 0.225\n[material]\ncontact_convention = \"lammps\"\n[test]\nfinal_strain = 0.02\n",
        "lammps scene",
    )
    .unwrap();
    assert_eq!(
        cfg.material.solid.contact_convention,
        dem_core::ContactConvention::Lammps
    );
    cfg.seed = small().seed;
    let lammps = resumed_from_file_equals_uninterrupted(cfg, "lammps");
    assert_ne!(bits(&granhet.state()), bits(&lammps.state()));
    let e =
        dem_core::io::parse_scene("[material]\ncontact_convention = \"pfc\"\n", "bad").unwrap_err();
    assert!(e.to_string().contains("material.contact_convention"), "{e}");
}

/// Checkpoints `cfg`'s run into a file mid-consolidation, resumes it from the file and
/// runs both to the end: the same bits. Returns the uninterrupted run.
fn resumed_from_file_equals_uninterrupted(cfg: BiaxialConfig, tag: &str) -> Biaxial {
    let dir = std::env::temp_dir().join(format!("granhet-resume-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.h5");
    // Uninterrupted reference.
    let mut full = Biaxial::new(cfg.clone()).unwrap();
    // Interrupted copy: checkpoint into a file mid-consolidation, drop it, reload.
    let mut part = Biaxial::new(cfg.clone()).unwrap();
    let mut w = RunWriter::create(&path, &scene_to_toml(&cfg), cfg.seed, true).unwrap();
    while part.phase() != Phase::Consolidate {
        part.advance().unwrap();
    }
    advance(&mut part, 300);
    w.checkpoint(&part.state()).unwrap();
    let at = part.simulation().step_count();
    drop(part);
    // The writer holds the output's lock while it lives.
    let e = RunWriter::resume(&path).unwrap_err();
    assert!(
        matches!(e, dem_core::io::IoError::Locked { pid: Some(p), .. } if p == std::process::id()),
        "{e}"
    );
    drop(w);
    let (_, toml, state) = RunWriter::resume(&path).unwrap();
    assert_eq!(state.sim.step, at);
    let stored = dem_core::io::parse_scene(&toml, "stored").unwrap();
    assert_eq!(stored, cfg);
    let mut resumed = Biaxial::resume(stored, state).unwrap();
    while !full.is_done() {
        full.advance().unwrap();
    }
    while !resumed.is_done() {
        resumed.advance().unwrap();
    }
    assert_eq!(bits(&full.state()), bits(&resumed.state()));
    assert_eq!(
        full.row().unwrap().map(f64::to_bits),
        resumed.row().unwrap().map(f64::to_bits)
    );
    // The file's checkpoint reads back as written.
    let f = RunFile::read(&dem_core::io::partial_path(&path)).unwrap();
    assert_eq!(f.checkpoint_steps, vec![at]);
    assert_eq!(f.status, "running");
    std::fs::remove_dir_all(&dir).unwrap();
    full
}

#[test]
fn snapshot_reads_back_as_written() {
    // A consolidating specimen has disk–disk and disk–wall contacts; the snapshot
    // read from the file equals the one written, contact by contact.
    let cfg = small();
    let dir = std::env::temp_dir().join(format!("granhet-snap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("run.h5");
    let mut b = Biaxial::new(cfg.clone()).unwrap();
    while b.phase() != Phase::Consolidate {
        b.advance().unwrap();
    }
    advance(&mut b, 200);
    let snap = b.snapshot();
    let mut w = RunWriter::create(&path, &scene_to_toml(&cfg), cfg.seed, true).unwrap();
    w.push_snapshot("test".into(), snap.clone());
    w.checkpoint(&b.state()).unwrap();
    let part = dem_core::io::partial_path(&path);
    let f = RunFile::read(&part).unwrap();
    assert_eq!(f.snapshots.len(), 1);
    assert_eq!(f.snapshots[0].contacts, snap.contacts.len());
    let d = dem_core::io::SnapshotDetail::read(&part, &f.snapshots[0].name).unwrap();
    assert_eq!(d.velocities, snap.velocities);
    assert_eq!(d.spins, snap.spins);
    assert_eq!(d.wall_stress, snap.wall_stress.to_vec());
    let walls: Vec<[f64; 2]> = snap.walls.iter().map(|w| w.force).collect();
    assert_eq!(d.wall_forces, walls);
    let (mut disk, mut wall) = (0, 0);
    for c in &snap.contacts {
        match c.j {
            dem_core::Partner::Particle(j) => {
                assert_eq!(d.pairs[disk], [c.i as i64, j as i64]);
                assert_eq!(d.forces[disk], c.force);
                assert_eq!(d.points[disk], c.point);
                assert_eq!(d.normal_force[disk], c.normal_force);
                assert_eq!(d.overlap[disk], c.overlap);
                disk += 1;
            }
            dem_core::Partner::Wall(k) => {
                assert_eq!(d.wall_particles[wall], c.i as i64);
                assert_eq!(d.wall_index[wall], k as i64);
                assert_eq!(d.wall_contact_forces[wall], c.force);
                wall += 1;
            }
        }
    }
    assert!(
        disk > 100 && wall > 10,
        "{disk} disk and {wall} wall contacts"
    );
    assert_eq!((d.pairs.len(), d.wall_particles.len()), (disk, wall));
    // A snapshot that is not in the file is an error naming the file.
    let missing = dem_core::io::SnapshotDetail::read(&part, "999999").unwrap_err();
    assert!(missing.to_string().contains("run.h5"), "{missing}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_rotation_free_state_with_torques_is_rejected() {
    let positions: Vec<[f64; 2]> = (0..10).map(|i| [0.0099 * i as f64, 0.0]).collect();
    let n = positions.len();
    let mut scene = dem_core::Scene::new(positions, vec![0.005; n]);
    scene.material.friction = 0.0;
    let mut physics = scene.physics();
    physics.friction = false;
    physics.rotation = false;
    scene.physics = Some(physics);
    let mut sim = Simulation::new(scene).unwrap();
    sim.run(10).unwrap();
    let state = sim.state();
    assert!(state.torque.iter().all(|&t| t == 0.0));
    Simulation::from_state(state.clone()).expect("the engine's own state is accepted");
    let mut edited = state;
    edited.torque[3] = 1e-3;
    match Simulation::from_state(edited) {
        Err(dem_core::DemError::InvalidParameter { field, .. }) => {
            assert_eq!(field, "state.torque")
        }
        other => panic!("expected the torque to be rejected, got {other:?}"),
    }
}

/// A particle's pairs as `i` are found by the pair list's order (sorted by the first
/// particle, then the second and the image, each once, `i < j`, as a rebuild leaves
/// it), so a checkpoint whose list breaks it is refused by name instead of gathering
/// the wrong slots or merging the wrong histories.
#[test]
fn a_checkpoint_with_its_pairs_out_of_order_is_rejected() {
    let positions: Vec<[f64; 2]> = (0..10).map(|i| [0.0099 * i as f64, 0.0]).collect();
    let n = positions.len();
    let mut sim = Simulation::new(dem_core::Scene::new(positions, vec![0.005; n])).unwrap();
    sim.run(10).unwrap();
    let state = sim.state();
    assert!(state.lists.pairs.len() >= 3, "{:?}", state.lists.pairs);
    Simulation::from_state(state.clone()).expect("the engine's own state is accepted");
    let swapped = |s: &mut dem_core::SimState| {
        let l = &mut s.lists;
        l.pairs.swap(0, 2);
        l.pair_shift.swap(0, 2);
        l.pair_force.swap(0, 2);
        l.pair_torque.swap(0, 2);
        l.pair_history.swap(0, 2);
        l.pair_normal_force.swap(0, 2);
    };
    let flipped = |s: &mut dem_core::SimState| {
        let p = &mut s.lists.pairs[1];
        *p = [p[1], p[0]];
    };
    // Still in order by the first particle, but listed twice: a rebuild's merge of
    // the histories would pair the wrong entries.
    let twice = |s: &mut dem_core::SimState| {
        let l = &mut s.lists;
        (l.pairs[2], l.pair_shift[2]) = (l.pairs[1], l.pair_shift[1]);
    };
    for edit in [swapped as fn(&mut dem_core::SimState), flipped, twice] {
        let mut edited = state.clone();
        edit(&mut edited);
        match Simulation::from_state(edited) {
            Err(dem_core::DemError::InvalidParameter { field, reason, .. }) => {
                assert_eq!(field, "state.lists");
                assert!(reason.contains("first particle"), "{reason}");
            }
            other => panic!("expected the list to be rejected, got {other:?}"),
        }
    }
}

/// Forces are summed from the contact list on demand, not stored: they are zero before
/// the first step, are the ones the step integrated, and a checkpoint whose forces
/// disagree with its own lists is refused by name.
#[test]
fn forces_are_the_integrated_ones_and_an_edited_force_is_rejected() {
    // A frictional, rotating column on a floor under gravity, undamped, so that
    // v_(k+1/2) - v_(k-1/2) = F_k dt / m exactly up to rounding (constant step).
    let positions: Vec<[f64; 2]> = (0..12)
        .map(|i| [0.0003 * (i % 3) as f64, 0.005 + 0.0098 * i as f64])
        .collect();
    let n = positions.len();
    let mut scene = dem_core::Scene::new(positions, vec![0.005; n]);
    scene.gravity = [0.0, -9.81];
    scene.damping.local = 0.0;
    scene.time_step = dem_core::TimeStep::Fixed(1e-6);
    scene.walls.push(Wall::new([0.0, 0.0], [0.0, 1.0]));
    let mut sim = Simulation::new(scene).unwrap();
    assert!(
        sim.forces().iter().all(|f| *f == [0.0, 0.0]),
        "no evaluation yet"
    );
    sim.run(200).unwrap();
    let v0 = sim.velocities();
    sim.run(1).unwrap();
    let (v1, f, m) = (sim.velocities(), sim.forces(), sim.masses());
    let touching = f.iter().filter(|f| f[0] != 0.0).count();
    assert!(touching > 3, "contacts carry forces: {touching}");
    for k in 0..n {
        for a in 0..2 {
            let dv = v1[k][a] - v0[k][a];
            let expect = f[k][a] / m[k] * 1e-6;
            // Rounding of v (|v| <= ~0.1 m/s, 1e-17 absolute) against dv >= 1e-11.
            assert!(
                (dv - expect).abs() <= 1e-9 * expect.abs() + 1e-16,
                "particle {k} axis {a}: dv {dv} against F dt / m {expect}"
            );
        }
    }
    let state = sim.state();
    assert_eq!(state.force.len(), n);
    let back = Simulation::from_state(state.clone()).expect("the engine's own state");
    let b = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(b(&back.forces().concat()), b(&f.concat()));
    assert_eq!(b(&back.torques()), b(&sim.torques()));
    assert!(
        sim.torques().iter().any(|&t| t != 0.0),
        "frictional contacts twist"
    );
    let mut edited = state;
    edited.force[5][1] += 1e-9;
    match Simulation::from_state(edited) {
        Err(dem_core::DemError::InvalidParameter { field, .. }) => {
            assert_eq!(field, "state.force")
        }
        other => panic!("expected the force to be rejected, got {other:?}"),
    }
}

#[test]
fn a_crafted_checkpoint_is_refused_naming_what_is_wrong() {
    let cfg = small();
    let mut b = Biaxial::new(cfg.clone()).unwrap();
    advance(&mut b, 200);
    let good = b.state();
    // Each edit of the arrays, and the name the error must carry.
    type Edit = Box<dyn Fn(&mut BTreeMap<String, Values>)>;
    let set_f = |name: &'static str, k: usize, v: f64| -> Edit {
        Box::new(move |m| match m.get_mut(name) {
            Some(Values::F64(x)) => x[k] = v,
            _ => panic!("{name}"),
        })
    };
    let set_i = |name: &'static str, k: usize, v: i64| -> Edit {
        Box::new(move |m| match m.get_mut(name) {
            Some(Values::I64(x)) => x[k] = v,
            _ => panic!("{name}"),
        })
    };
    let cases: Vec<(&str, Edit)> = vec![
        ("radius", set_f("radius", 3, -0.005)),
        ("inv_mass", set_f("inv_mass", 0, f64::INFINITY)),
        ("pos", set_f("pos", 5, f64::NAN)),
        ("walls", set_f("wall_normal", 0, 0.5)),
        ("skin", set_f("skin", 0, f64::NAN)),
        ("law", set_f("law.kn", 0, -1.0)),
        (
            "periodic",
            Box::new(|m| {
                m.insert("periodic_x".into(), Values::F64(vec![1.0, 0.0]));
            }),
        ),
        ("id", set_i("id", 0, -1)),
        ("image", set_i("image", 0, i64::from(i32::MAX) + 1)),
        ("pair_shift", set_i("pair_shift", 0, 300)),
        ("phase_steps", set_i("phase_steps", 0, i64::MAX)),
        ("stage", set_i("stage", 0, 1000)),
        ("next_snapshot", set_i("next_snapshot", 0, 1000)),
        ("step", set_i("step", 0, -1)),
    ];
    for (what, edit) in cases {
        let mut m = by_name(&good);
        edit(&mut m);
        let e = match from_arrays(m) {
            Err(e) => e.to_string(),
            Ok(state) => match Biaxial::resume(cfg.clone(), state) {
                Err(e) => e.to_string(),
                Ok(_) => panic!("{what}: accepted"),
            },
        };
        assert!(e.contains(what), "{what}: {e}");
    }
    // The untouched arrays still resume.
    Biaxial::resume(cfg, from_arrays(by_name(&good)).unwrap()).unwrap();
}

/// Run files of format versions 1 to 3 (and checkpoints of version 1) stored the
/// scalars of the state as positional vectors (`law`, `clock`, `counters`, `energy`,
/// ...). Two run files of format version 3, written by granhet 0.1.0 before the
/// scalars were named, from the scenes beside them: the Hertz default, and the
/// linear model with rolling resistance, whose datasets that version wrote only when
/// set (`contact_model`, `damping_ratios`, `rolling`, `energy_rolling`, a fifth
/// physics flag). Their final states read back bit for bit as the state a fresh run
/// of the same scene ends in, and resume. Only the pairs' normal forces differ: that
/// build stored the kernel's, this one derives them from the force and the current
/// normal (see `Contact::normal_force`), so they agree to the force's turn over the
/// last step.
#[test]
fn format_version_3_files_read_into_the_same_state() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/positional-state");
    for name in ["hertz", "linear_rolling"] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
        let cfg = dem_core::io::parse_scene(&text, name).unwrap();
        let path = dir.join(format!("{name}.h5"));
        {
            // The fixture is what it says: a version-3 file with positional vectors.
            let f = hdf5::File::open(&path).unwrap();
            let version: i64 = f.attr("format_version").unwrap().read_scalar().unwrap();
            assert_eq!(version, 3, "{name}");
            let cps = f.group("checkpoints").unwrap();
            let last = cps.member_names().unwrap().pop().unwrap();
            let state = cps.group(&last).unwrap().member_names().unwrap();
            for vector in ["law", "clock", "counters", "energy", "physics", "protocol"] {
                assert!(state.iter().any(|n| n == vector), "{name}: {state:?}");
            }
        }
        let mut old = RunFile::last_state(&path).unwrap();
        let mut b = Biaxial::new(cfg.clone()).unwrap();
        while !b.is_done() {
            b.advance().unwrap();
        }
        let fresh = b.state();
        assert!(fresh.sim.step > 1000, "{name}: {}", fresh.sim.step);
        // The last step moved pair k's two disks apart by (v_j - v_i) dt, which turns
        // their unit normal by at most 2 |v_j - v_i| dt / d, with the distance d at
        // least half the radii's sum (the overlap limit is far below): the stored
        // normal force and the derived one differ by at most |f| times that, plus
        // rounding (1e-12 |f|).
        let (o, f) = (&old.sim, &fresh.sim);
        let touching = f
            .lists
            .pair_force
            .iter()
            .filter(|p| **p != [0.0, 0.0])
            .count();
        assert!(touching > 50, "{name}: {touching} contacts");
        for (k, &[i, j]) in f.lists.pairs.iter().enumerate() {
            let (i, j) = (i as usize, j as usize);
            let force = f.lists.pair_force[k];
            let dv = [f.vel[j][0] - f.vel[i][0], f.vel[j][1] - f.vel[i][1]];
            let turn = 2.0 * dv[0].hypot(dv[1]) * f.dt / (0.5 * (f.radius[i] + f.radius[j]));
            let bound = force[0].hypot(force[1]) * (turn + 1e-12);
            let (stored, derived) = (o.lists.pair_normal_force[k], f.lists.pair_normal_force[k]);
            assert!(
                (stored - derived).abs() <= bound,
                "{name}: pair {k}: stored {stored} N, derived {derived} N, bound {bound} N"
            );
        }
        old.sim.lists.pair_normal_force = f.lists.pair_normal_force.clone();
        assert_eq!(bits(&old), bits(&fresh), "{name}");
        assert_eq!(old.sim.law.rolling.is_some(), name == "linear_rolling");
        Biaxial::resume(cfg, old).unwrap();
    }
}
