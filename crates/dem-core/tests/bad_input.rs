//! Every scene parameter is validated at construction: each violation is a typed
//! error naming the field and, where it applies, the particle or wall.

mod common;

use common::R;
use dem_core::{DemError, Periodic, Physics, Scene, Simulation, TimeStep, Wall};

fn base() -> Scene {
    Scene::new(vec![[0.0, 0.0], [0.02, 0.0]], vec![R, R])
}

/// A field name and the change to a valid scene that breaks it.
type Case = (&'static str, Box<dyn Fn(&mut Scene)>);

fn err(scene: Scene) -> DemError {
    Simulation::new(scene).expect_err("the scene must be rejected")
}

fn field_of(e: &DemError) -> &'static str {
    match e {
        DemError::InvalidParameter { field, .. } => field,
        DemError::InvalidParticle { field, .. } => field,
        DemError::InvalidWall { field, .. } => field,
        DemError::LengthMismatch { field, .. } => field,
        other => panic!("no field in {other:?}"),
    }
}

#[test]
fn material_parameters_out_of_range_name_their_field() {
    let cases: Vec<Case> = vec![
        ("material.kn", Box::new(|s| s.material.kn = -1.0)),
        ("material.kn", Box::new(|s| s.material.kn = f64::NAN)),
        ("material.ks", Box::new(|s| s.material.ks = -5e8)),
        (
            "material.friction",
            Box::new(|s| s.material.friction = -0.1),
        ),
        (
            "material.wall_friction",
            Box::new(|s| s.material.wall_friction = f64::INFINITY),
        ),
        ("material.density", Box::new(|s| s.material.density = 0.0)),
        (
            "material.thickness",
            Box::new(|s| s.material.thickness = -1.0),
        ),
        ("damping.local", Box::new(|s| s.damping.local = 1.0)),
        (
            "damping.viscous_normal",
            Box::new(|s| s.damping.viscous_normal = -1.0),
        ),
        (
            "time_step.factor",
            Box::new(|s| s.time_step = TimeStep::auto(1.5)),
        ),
        (
            "time_step.dt",
            Box::new(|s| s.time_step = TimeStep::Fixed(0.0)),
        ),
        ("gravity", Box::new(|s| s.gravity = [0.0, f64::NAN])),
        ("neighbor.skin", Box::new(|s| s.neighbor.skin = Some(-1e-3))),
        (
            "limits.max_overlap_ratio",
            Box::new(|s| s.limits.max_overlap_ratio = 0.0),
        ),
    ];
    for (field, apply) in cases {
        let mut s = base();
        apply(&mut s);
        let e = err(s);
        assert_eq!(field_of(&e), field, "{e}");
        assert!(e.to_string().contains(field), "{e}");
    }
}

#[test]
fn particle_inputs_name_the_particle() {
    let mut s = base();
    s.positions[1] = [f64::NAN, 0.0];
    assert!(matches!(
        err(s),
        DemError::InvalidParticle {
            index: 1,
            field: "position",
            ..
        }
    ));
    let mut s = base();
    s.radii[0] = 0.0;
    assert!(matches!(
        err(s),
        DemError::InvalidParticle {
            index: 0,
            field: "radius",
            ..
        }
    ));
    let mut s = base();
    s.radii[1] = -R;
    assert!(matches!(
        err(s),
        DemError::InvalidParticle {
            index: 1,
            field: "radius",
            ..
        }
    ));
    let mut s = base();
    s.velocities = vec![[0.0, 0.0], [f64::INFINITY, 0.0]];
    assert!(matches!(
        err(s),
        DemError::InvalidParticle {
            index: 1,
            field: "velocity",
            ..
        }
    ));
    let mut s = base();
    s.radii.pop();
    assert!(matches!(
        err(s),
        DemError::LengthMismatch {
            field: "radii",
            got: 1,
            expected: 2
        }
    ));
    let mut s = base();
    s.spins = vec![0.0];
    assert!(matches!(
        err(s),
        DemError::LengthMismatch { field: "spins", .. }
    ));
}

#[test]
fn walls_that_cross_or_leave_particles_outside_are_rejected() {
    let mut s = base();
    s.walls = vec![
        Wall::new([0.0, 1.0], [0.0, 1.0]),
        Wall::new([0.0, 0.0], [0.0, -1.0]),
    ];
    // The floor at y = 1 faces up, the ceiling at y = 0 faces down: they have crossed.
    match err(s) {
        DemError::WallsCross { a: 0, b: 1, gap } => assert!(gap < 0.0),
        other => panic!("{other:?}"),
    }
    let mut s = base();
    s.walls = vec![Wall::new([0.01, 0.0], [1.0, 0.0])];
    match err(s) {
        DemError::ParticleOutsideWall {
            index: 0,
            wall: 0,
            distance,
        } => {
            assert!((distance - 0.01).abs() < 1e-15)
        }
        other => panic!("{other:?}"),
    }
    let mut s = base();
    s.walls = vec![Wall::new([0.0, 0.0], [0.0, 0.0])];
    assert!(matches!(
        err(s),
        DemError::InvalidWall {
            index: 0,
            field: "normal",
            ..
        }
    ));
}

#[test]
fn periodic_boxes_are_checked() {
    let mut s = base();
    s.periodic = Periodic {
        x: Some([-0.1, 0.1]),
        y: None,
    };
    s.positions[1] = [0.2, 0.0];
    assert!(matches!(
        err(s),
        DemError::ParticleOutsideBox {
            index: 1,
            axis: "x",
            ..
        }
    ));
    let mut s = base();
    s.periodic = Periodic {
        x: Some([-0.01, 0.011]),
        y: None,
    };
    assert_eq!(field_of(&err(s)), "periodic.x");
    let mut s = base();
    s.periodic = Periodic {
        x: Some([-0.1, 0.1]),
        y: None,
    };
    s.walls = vec![Wall::new([-0.05, 0.0], [1.0, 0.0])];
    assert!(matches!(
        err(s),
        DemError::InvalidWall {
            field: "normal",
            ..
        }
    ));
}

#[test]
fn declared_physics_may_not_drop_what_the_material_needs() {
    let mut s = base();
    s.physics = Some(Physics {
        friction: false,
        rotation: true,
        viscous_damping: false,
        rolling: false,
        track_energy: false,
    });
    assert_eq!(field_of(&err(s)), "physics.friction");
    let mut s = base();
    s.material.friction = 0.0;
    s.damping.viscous_normal = 10.0;
    s.physics = Some(Physics {
        friction: false,
        rotation: true,
        viscous_damping: false,
        rolling: false,
        track_energy: false,
    });
    assert_eq!(field_of(&err(s)), "physics.viscous_damping");
}

#[test]
fn accessors_reject_bad_indices_and_values() {
    let mut s = base();
    s.walls = vec![Wall::new([0.0, -1.0], [0.0, 1.0])];
    let mut sim = Simulation::new(s).unwrap();
    assert!(matches!(
        sim.set_wall_velocity(3, [0.0, 0.0]),
        Err(DemError::IndexOutOfRange {
            what: "wall",
            index: 3,
            len: 1
        })
    ));
    assert!(matches!(
        sim.set_wall_velocity(0, [f64::NAN, 0.0]),
        Err(DemError::InvalidWall {
            index: 0,
            field: "velocity",
            ..
        })
    ));
    sim.set_wall_velocity(0, [0.0, 0.1]).unwrap();
    sim.step().unwrap();
    assert!(sim.walls()[0].point[1] > -1.0);
}
