//! A disk pressed on a floor by gravity and pushed sideways by a frictionless wall:
//! the floor's tangential force grows with the spring (`ks sqrt(delta r)` times the
//! displacement since the contact formed), then stays at `mu F_n` while the disk
//! slides. Rotation is off so that the disk slides instead of rolling.

mod common;

use common::R;
use dem_core::{Damping, Material, Partner, Physics, Scene, Simulation, Wall};

#[test]
fn tangential_force_grows_with_the_spring_then_caps_at_coulomb() {
    let mu = 0.3;
    let material = Material {
        friction: 0.0,
        wall_friction: mu,
        ..Material::default()
    };
    let g = 100.0;
    // Start at the static overlap under gravity: m g = kn sqrt(r) delta^1.5.
    let m = material.mass(R);
    let delta0 = (m * g / (material.kn * R.sqrt())).powf(2.0 / 3.0);
    let mut scene = Scene::new(vec![[0.0, R - delta0]], vec![R]);
    scene.material = material;
    scene.damping = Damping {
        local: 0.7,
        viscous_normal: 0.0,
        ..Damping::default()
    };
    scene.gravity = [0.0, -g];
    let floor = Wall::new([-1.0, 0.0], [0.0, 1.0]);
    let mut pusher = Wall::new([-R - 1e-4, 0.0], [1.0, 0.0]);
    pusher.velocity = [0.05, 0.0];
    scene.walls = vec![floor, pusher];
    scene.physics = Some(Physics {
        friction: true,
        rotation: false,
        viscous_damping: false,
        rolling: false,
        track_energy: false,
    });
    let mut sim = Simulation::new(scene).unwrap();
    let x0 = sim.positions()[0][0];
    let mut growing = 0;
    let mut sliding = 0;
    let mut last_ft = 0.0f64;
    for _ in 0..20_000 {
        sim.step().unwrap();
        let Some(c) = sim.contacts().into_iter().find(|c| c.j == Partner::Wall(0)) else {
            continue;
        };
        let ft = c.tangential_force[0].abs();
        let cap = mu * c.normal_force;
        // The history is the displacement since the contact formed (the floor is at
        // rest): x at the force evaluation minus x0. Forces refer to the positions
        // before the last step: x - v dt.
        let x_eval = sim.positions()[0][0] - sim.velocities()[0][0] * sim.dt();
        let spring = material.ks * (c.overlap * R).sqrt() * (x_eval - x0);
        if ft < cap * (1.0 - 1e-12) {
            // Elastic phase: the force is the spring, to rounding.
            assert!(
                (ft - spring.abs()).abs() <= 1e-9 * cap,
                "ft {ft} spring {spring}"
            );
            assert!(ft >= last_ft - 1e-12 * cap, "the spring force must grow");
            growing += 1;
        } else {
            // Sliding: exactly on the Coulomb circle.
            assert!((ft - cap).abs() <= 1e-12 * cap, "ft {ft} cap {cap}");
            assert!(
                spring.abs() >= cap * (1.0 - 1e-9),
                "slides only past the cap"
            );
            sliding += 1;
        }
        last_ft = ft;
    }
    assert!(growing > 10, "{growing} steps of elastic growth");
    assert!(sliding > 1000, "{sliding} steps of sliding");
    // The pusher carries the disk along at its speed.
    assert!(sim.velocities()[0][0] > 0.04);
}
