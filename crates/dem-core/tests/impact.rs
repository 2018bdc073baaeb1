//! Normal impact under SPEC Eq. 2 with `ks = 0` and no damping, disk–disk and
//! disk–wall, against the Hertz solution of SPEC section 7:
//! `K = kn sqrt(R*)`, `delta_max = (5 m* v0^2 / (4 K))^(2/5)`,
//! `t_c = 2.943275 delta_max / v0`, restitution 1.

mod common;

use common::R;
use dem_core::{Damping, Material, Scene, Simulation, TimeStep, Wall};

struct Impact {
    delta_max: f64,
    contact_time: f64,
    restitution: f64,
    expected_delta: f64,
    expected_time: f64,
    steps_in_contact: usize,
}

/// Runs the collision and measures it from the sampled overlap: the start and end
/// of contact by linear interpolation of the overlap's zero crossings (the overlap is
/// linear in time there, force ~ delta^1.5), the peak by a parabola through the
/// three largest samples.
fn impact(wall: bool, factor: f64, offset: f64) -> Impact {
    let v0 = 1.0;
    let material = Material {
        ks: 0.0,
        friction: 0.0,
        ..Material::default()
    };
    let gap = 2e-4;
    let mut scene = if wall {
        let mut s = Scene::new(vec![[offset, offset + R + gap]], vec![R]);
        s.velocities = vec![[0.0, -v0]];
        s.walls.push(Wall::new([offset, offset], [0.0, 1.0]));
        s
    } else {
        let mut s = Scene::new(
            vec![
                [offset - R - gap / 2.0, offset],
                [offset + R + gap / 2.0, offset],
            ],
            vec![R, R],
        );
        s.velocities = vec![[v0 / 2.0, 0.0], [-v0 / 2.0, 0.0]];
        s
    };
    scene.material = material;
    scene.damping = Damping::none();
    scene.time_step = TimeStep::auto(factor);
    let m = material.mass(R);
    let (mstar, rstar) = if wall { (m, R) } else { (m / 2.0, R / 2.0) };
    let k = material.kn * rstar.sqrt();
    let expected_delta = (5.0 * mstar * v0 * v0 / (4.0 * k)).powf(0.4);
    let expected_time = 2.943275 * expected_delta / v0;

    let mut sim = Simulation::new(scene).unwrap();
    let overlap = |sim: &Simulation| {
        let x = sim.positions();
        if wall {
            R - (x[0][1] - offset)
        } else {
            2.0 * R - (x[1][0] - x[0][0]).hypot(x[1][1] - x[0][1])
        }
    };
    let mut samples = vec![(sim.time(), overlap(&sim))];
    while samples.len() < 100_000 {
        sim.step().unwrap();
        let d = overlap(&sim);
        samples.push((sim.time(), d));
        let touched = samples.iter().any(|s| s.1 > 0.0);
        if touched && d < -gap {
            break;
        }
    }
    let first = samples.iter().position(|s| s.1 > 0.0).unwrap();
    let last = samples.iter().rposition(|s| s.1 > 0.0).unwrap();
    let cross = |a: (f64, f64), b: (f64, f64)| a.0 + (0.0 - a.1) / (b.1 - a.1) * (b.0 - a.0);
    let t_start = cross(samples[first - 1], samples[first]);
    let t_end = cross(samples[last], samples[last + 1]);
    let k = (first..=last)
        .max_by(|&a, &b| samples[a].1.total_cmp(&samples[b].1))
        .unwrap();
    let (t0, d0) = samples[k - 1];
    let (t1, d1) = samples[k];
    let (t2, d2) = samples[k + 1];
    // Parabola through three (possibly unevenly spaced) samples: its vertex value.
    let denom = (t0 - t1) * (t0 - t2) * (t1 - t2);
    let a = (t2 * (d1 - d0) + t1 * (d0 - d2) + t0 * (d2 - d1)) / denom;
    let b = (t2 * t2 * (d0 - d1) + t1 * t1 * (d2 - d0) + t0 * t0 * (d1 - d2)) / denom;
    let c = d1 - a * t1 * t1 - b * t1;
    let delta_max = c - b * b / (4.0 * a);
    let v = sim.velocities();
    let v_out = if wall { v[0][1] } else { v[1][0] - v[0][0] };
    Impact {
        delta_max,
        contact_time: t_end - t_start,
        restitution: v_out / v0,
        expected_delta,
        expected_time,
        steps_in_contact: last - first + 1,
    }
}

fn check(wall: bool) {
    let r = impact(wall, 0.2, 0.0);
    let e_delta = (r.delta_max - r.expected_delta).abs() / r.expected_delta;
    let e_time = (r.contact_time - r.expected_time).abs() / r.expected_time;
    eprintln!(
        "wall={wall}: delta_max error {e_delta:.2e}, contact time error {e_time:.2e}, e = {:.6}, {} steps in contact",
        r.restitution, r.steps_in_contact
    );
    // Tolerances of the DEM-core issue at the default time-step factor.
    assert!(
        e_delta < 5e-3,
        "delta_max {} vs {}",
        r.delta_max,
        r.expected_delta
    );
    assert!(
        e_time < 5e-3,
        "t_c {} vs {}",
        r.contact_time,
        r.expected_time
    );
    assert!(
        (r.restitution - 1.0).abs() < 1e-3,
        "restitution {}",
        r.restitution
    );
}

#[test]
fn disk_disk_impact_matches_hertz() {
    check(false);
}

#[test]
fn disk_wall_impact_matches_hertz() {
    check(true);
}

#[test]
fn impact_errors_shrink_with_the_time_step() {
    let coarse = impact(false, 0.4, 0.0);
    let fine = impact(false, 0.1, 0.0);
    let err = |r: &Impact| (r.contact_time - r.expected_time).abs() / r.expected_time;
    assert!(
        err(&fine) < err(&coarse),
        "{} !< {}",
        err(&fine),
        err(&coarse)
    );
}

#[test]
fn impact_far_from_the_origin_matches_impact_at_the_origin() {
    // Coordinates of 1e6 m keep ~1e-10 m of absolute precision (f64 spacing at 1e6 is
    // 1.2e-10); against an overlap of 2e-4 m that is 1e-6 relative per operation, and a
    // few hundred steps accumulate well under 1e-4.
    for wall in [false, true] {
        let near = impact(wall, 0.2, 0.0);
        let far = impact(wall, 0.2, 1e6);
        assert!((far.delta_max - near.delta_max).abs() < 1e-4 * near.delta_max);
        assert!((far.contact_time - near.contact_time).abs() < 1e-4 * near.contact_time);
        assert!((far.restitution - near.restitution).abs() < 1e-4);
    }
}
