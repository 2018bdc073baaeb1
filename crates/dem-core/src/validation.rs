//! Reference problems with known answers, shared by the tests and the speed–accuracy
//! study: the normal impact of SPEC section 7.

use crate::{Damping, Material, Result, Scene, Simulation, TimeStep, Wall};

/// A normal impact measured against the Hertz solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NormalImpact {
    /// Largest overlap, m (vertex of a parabola through the three largest samples).
    pub delta_max: f64,
    /// Contact duration, s (zero crossings of the overlap, linearly interpolated).
    pub contact_time: f64,
    /// Separation speed over approach speed.
    pub restitution: f64,
    /// Hertz: `(5 m* v0^2 / (4 K))^(2/5)` with `K = kn sqrt(R*)`.
    pub expected_delta: f64,
    /// Hertz: `2.943275 delta_max / v0`.
    pub expected_time: f64,
    /// Steps with a positive overlap.
    pub steps_in_contact: usize,
}

/// Two disks of radius `radius` (or one and a wall, `wall`) meeting at 1 m/s under
/// Eq. 2 with `ks = 0` and no damping, the paper's material otherwise, at the
/// automatic step of `factor`; everything shifted by `offset` along both axes (far
/// from the origin, rounding of the positions shows). The overlap is sampled every
/// step: the start and end of contact by linear interpolation of its zero crossings
/// (it is linear in time there, the force ~ delta^1.5), the peak by a parabola
/// through the three largest samples. Disks that never touch give NaN figures.
pub fn normal_impact(wall: bool, factor: f64, offset: f64, radius: f64) -> Result<NormalImpact> {
    let (r, v0, gap) = (radius, 1.0, 0.04 * radius);
    let material = Material {
        ks: 0.0,
        friction: 0.0,
        ..Material::default()
    };
    let mut scene = if wall {
        let mut s = Scene::new(vec![[offset, offset + r + gap]], vec![r]);
        s.velocities = vec![[0.0, -v0]];
        s.walls.push(Wall::new([offset, offset], [0.0, 1.0]));
        s
    } else {
        let mut s = Scene::new(
            vec![
                [offset - r - gap / 2.0, offset],
                [offset + r + gap / 2.0, offset],
            ],
            vec![r, r],
        );
        s.velocities = vec![[v0 / 2.0, 0.0], [-v0 / 2.0, 0.0]];
        s
    };
    scene.material = material;
    scene.damping = Damping::none();
    scene.time_step = TimeStep::auto(factor);
    let m = material.mass(r);
    let (mstar, rstar) = if wall { (m, r) } else { (m / 2.0, r / 2.0) };
    let k = material.kn * rstar.sqrt();
    let expected_delta = (5.0 * mstar * v0 * v0 / (4.0 * k)).powf(0.4);
    let expected_time = 2.943275 * expected_delta / v0;
    let mut sim = Simulation::new(scene)?;
    let overlap = |sim: &Simulation| {
        let x = sim.positions();
        if wall {
            r - (x[0][1] - offset)
        } else {
            2.0 * r - (x[1][0] - x[0][0]).hypot(x[1][1] - x[0][1])
        }
    };
    let mut samples = vec![(sim.time(), overlap(&sim))];
    let mut touched = false;
    while samples.len() < 1_000_000 {
        sim.step()?;
        let d = overlap(&sim);
        samples.push((sim.time(), d));
        touched |= d > 0.0;
        if touched && d < -gap {
            break;
        }
    }
    let (Some(first), Some(last)) = (
        samples.iter().position(|s| s.1 > 0.0),
        samples.iter().rposition(|s| s.1 > 0.0),
    ) else {
        // Never touched: nothing to measure.
        return Ok(NormalImpact {
            delta_max: f64::NAN,
            contact_time: f64::NAN,
            restitution: f64::NAN,
            expected_delta,
            expected_time,
            steps_in_contact: 0,
        });
    };
    // The first sample is apart (the gap) and the loop stops once apart again, so a
    // sample exists on each side of the contact.
    let last = last.min(samples.len() - 2);
    let cross = |a: (f64, f64), b: (f64, f64)| a.0 + (0.0 - a.1) / (b.1 - a.1) * (b.0 - a.0);
    let t_start = cross(samples[first - 1], samples[first]);
    let t_end = cross(samples[last], samples[last + 1]);
    let k = (first..=last)
        .max_by(|&a, &b| samples[a].1.total_cmp(&samples[b].1))
        .unwrap_or(first);
    let (t0, d0) = samples[k - 1];
    let (t1, d1) = samples[k];
    let (t2, d2) = samples[k + 1];
    // Parabola through three (possibly unevenly spaced) samples: its vertex value.
    let denom = (t0 - t1) * (t0 - t2) * (t1 - t2);
    let a = (t2 * (d1 - d0) + t1 * (d0 - d2) + t0 * (d2 - d1)) / denom;
    let b = (t2 * t2 * (d0 - d1) + t1 * t1 * (d2 - d0) + t0 * t0 * (d1 - d2)) / denom;
    let c = d1 - a * t1 * t1 - b * t1;
    let v = sim.velocities();
    let v_out = if wall { v[0][1] } else { v[1][0] - v[0][0] };
    Ok(NormalImpact {
        delta_max: c - b * b / (4.0 * a),
        contact_time: t_end - t_start,
        restitution: v_out / v0,
        expected_delta,
        expected_time,
        steps_in_contact: last - first + 1,
    })
}
