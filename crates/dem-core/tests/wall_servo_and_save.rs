//! Servo-controlled walls of a plain `Simulation` (`control::WallControl`) and its
//! save and load (`io::save_simulation`, `io::load_simulation`): the servos hold
//! their stress, a saved simulation continues bit for bit with its servos, and bad
//! servos and files are refused by name.

use dem_core::control::{Load, Span, WallControl, WallServo, run_controlled, span_length};
use dem_core::io::{IoError, load_simulation, save_simulation};
use dem_core::protocol::{Biaxial, BiaxialConfig, Phase};
use dem_core::{Simulation, Wall};

/// A generated specimen (0.06 m x 0.06 m of the preset's disks) at the end of its
/// generation, in a plain simulation with its four walls.
fn specimen() -> Simulation {
    let mut cfg = BiaxialConfig::default();
    cfg.specimen.width = 0.06;
    cfg.specimen.height = 0.06;
    let mut b = Biaxial::new(cfg).unwrap();
    while b.phase() != Phase::Consolidate {
        b.advance().unwrap();
    }
    let s = b.simulation();
    let mut scene = dem_core::Scene::new(s.positions(), s.radii());
    scene.walls = vec![
        Wall::new([0.0, 0.0], [0.0, 1.0]),
        Wall::new([0.0, 0.06], [0.0, -1.0]),
        Wall::new([0.0, 0.0], [1.0, 0.0]),
        Wall::new([0.06, 0.0], [-1.0, 0.0]),
    ];
    Simulation::new(scene).unwrap()
}

fn servos(stress: f64, integral_steps: f64) -> Vec<WallControl> {
    [(0, (2, 3)), (1, (2, 3)), (2, (0, 1)), (3, (0, 1))]
        .into_iter()
        .map(|(wall, (a, b))| WallControl {
            wall,
            load: Load::Stress {
                stress,
                span: Span::Between(a, b),
            },
            servo: WallServo {
                alpha: 0.5,
                max_speed: 0.05,
                integral_steps,
            },
            integral: 0.0,
        })
        .collect()
}

#[test]
fn servo_walls_hold_their_stress() {
    let mut sim = specimen();
    let mut c = servos(1e5, 0.0);
    for w in &c {
        w.check(&sim).unwrap();
    }
    run_controlled(&mut sim, &mut c, 20_000).unwrap();
    for w in &c {
        let (target, measured) = (w.target_force(&sim), w.measured_force(&sim));
        // The stress times the current span between the bounding walls (m) times
        // the thickness (1 m); the walls have moved from their 0.06 m.
        let Load::Stress { span, .. } = w.load else {
            unreachable!("stress servos")
        };
        let length = span_length(&sim, span);
        assert_eq!(target, 1e5 * length * sim.thickness());
        assert!(length > 0.03 && length < 0.09 && length != 0.06, "{length}");
        assert!(
            (measured / target - 1.0).abs() < 1e-3,
            "wall {}: {measured} against {target}",
            w.wall
        );
    }
}

#[test]
fn a_saved_simulation_continues_bit_for_bit_with_its_servos() {
    let dir = std::env::temp_dir().join(format!("granhet-save-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("state.h5");
    let (mut whole, mut cw) = (specimen(), servos(1e5, 200.0));
    run_controlled(&mut whole, &mut cw, 3000).unwrap();
    let (mut cut, mut cc) = (specimen(), servos(1e5, 200.0));
    run_controlled(&mut cut, &mut cc, 1500).unwrap();
    save_simulation(&path, &cut, &cc, false).unwrap();
    assert!(matches!(
        save_simulation(&path, &cut, &cc, false),
        Err(IoError::Exists { .. })
    ));
    let (mut back, mut cb) = load_simulation(&path).unwrap();
    assert_eq!(cb, cc, "the servos and their integral terms");
    run_controlled(&mut back, &mut cb, 1500).unwrap();
    assert_eq!(back.state(), whole.state());
    assert_eq!(cb, cw);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_servos_are_refused_by_name() {
    let sim = specimen();
    let base = servos(1e5, 0.0)[0];
    let err = |c: WallControl| c.check(&sim).unwrap_err().to_string();
    let with = |f: fn(&mut WallControl)| {
        let mut c = base;
        f(&mut c);
        c
    };
    assert!(err(with(|c| c.servo.alpha = 0.0)).contains("servo.alpha"));
    assert!(err(with(|c| c.servo.max_speed = f64::NAN)).contains("servo.max_speed"));
    assert!(err(with(|c| c.servo.integral_steps = -1.0)).contains("servo.integral_steps"));
    assert!(err(with(|c| c.wall = 9)).contains("wall"));
    assert!(err(with(|c| c.load = Load::Force(-1.0))).contains("servo.target"));
    let not_facing = |c: &mut WallControl| {
        c.load = Load::Stress {
            stress: 1e5,
            span: Span::Between(1, 2),
        }
    };
    assert!(err(with(not_facing)).contains("face each other"));
    let no_length = |c: &mut WallControl| {
        c.load = Load::Stress {
            stress: 1e5,
            span: Span::Fixed(0.0),
        }
    };
    assert!(err(with(no_length)).contains("servo.length"));
}

/// A simulation file of format version 1, whose state stored its scalars as
/// positional vectors (`law`, `clock`, `counters`, `energy`, `stats_*`), written by
/// granhet 0.1.0 (`tests/data/positional-state/make_simulation.py`): it loads with the
/// step, time, time step, energies and statistics granhet reported when it saved it,
/// and 200 steps later its disks are where that version put them, bit for bit.
#[test]
fn a_version_1_simulation_file_loads_and_continues_as_written() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/positional-state");
    let (mut sim, servos) = dem_core::io::load_simulation(&dir.join("simulation.h5")).unwrap();
    assert!(servos.is_empty());
    let text = std::fs::read_to_string(dir.join("simulation-values.toml")).unwrap();
    let want: toml::Table = toml::from_str(&text).unwrap();
    let num = |k: &str| match &want[k] {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => panic!("{k}: {other:?}"),
    };
    let e = sim.energy().unwrap();
    let s = sim.stats();
    let got = [
        ("step", sim.step_count() as f64),
        ("time", sim.time()),
        ("dt", sim.dt()),
        ("energy.kinetic_translation", e.kinetic_translation),
        ("energy.kinetic_rotation", e.kinetic_rotation),
        ("energy.elastic_normal", e.elastic_normal),
        ("energy.elastic_tangential", e.elastic_tangential),
        ("energy.dissipated_friction", e.dissipated_friction),
        (
            "energy.dissipated_local_damping",
            e.dissipated_local_damping,
        ),
        ("energy.dissipated_viscous", e.dissipated_viscous),
        ("energy.external_work", e.external_work),
        ("energy.tangential_coupling", e.tangential_coupling),
        ("energy.elastic_rolling", e.elastic_rolling),
        ("energy.dissipated_rolling", e.dissipated_rolling),
        ("stats.contacts", s.contacts as f64),
        ("stats.wall_contacts", s.wall_contacts as f64),
        ("stats.sliding", s.sliding as f64),
        ("stats.sum_normal_force", s.sum_normal_force),
        ("stats.max_overlap_ratio", s.max_overlap_ratio),
        ("stats.kinetic_energy", s.kinetic_energy),
    ];
    for (k, v) in got {
        assert_eq!(v.to_bits(), num(k).to_bits(), "{k}: {v} against {}", num(k));
    }
    sim.run(200).unwrap();
    let after: Vec<u64> = sim
        .positions()
        .iter()
        .flatten()
        .map(|x| x.to_bits())
        .collect();
    let toml::Value::Array(want_after) = &want["positions_after_200"] else {
        panic!("positions_after_200");
    };
    let want_after: Vec<u64> = want_after
        .iter()
        .map(|v| v.as_float().unwrap().to_bits())
        .collect();
    assert_eq!(after, want_after);
}
