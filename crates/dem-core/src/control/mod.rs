//! Servo control of walls: a wall moves along its normal so that the stress the
//! particles exert on it approaches a target (SPEC section 2, biaxial test).

use crate::state::WallState;
use crate::{DemError, Simulation};

/// A stress servo on one wall: `v = G (sigma_measured - sigma_target)` along the
/// outward direction (the wall backs off when the stress is above the target), with
/// `G = alpha A / (k dt)`, `A` the loaded wall area (length times thickness), `k` the
/// sum of the normal contact stiffnesses on the wall and `dt` the time step, and the
/// speed capped at `max_speed`.
///
/// With this gain a step of the servo removes the fraction `alpha` of the stress
/// error if the packing behind the wall responds like the springs touching it; `alpha
/// < 1` keeps the loop from overshooting.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallServo {
    /// Relaxation factor alpha, in (0, 1]. Default 0.5 (SPEC: "about 0.5").
    pub alpha: f64,
    /// Largest wall speed, m/s.
    pub max_speed: f64,
    /// Integral time of the optional integral term, in servo updates (steps); 0
    /// turns it off, leaving SPEC's purely proportional law.
    pub integral_steps: f64,
}

impl WallServo {
    /// The speed along the wall's outward direction (positive: the wall moves away
    /// from the particles), m/s. `measured` and `target` are compression-positive
    /// stresses, Pa; `area` the wall's loaded area, m^2; `stiffness` the sum of its
    /// contact stiffnesses, N/m; `dt` the time step, s. A wall that touches nothing
    /// (`stiffness` 0) approaches at the capped speed when below the target.
    pub fn outward_speed(
        &self,
        measured: f64,
        target: f64,
        area: f64,
        stiffness: f64,
        dt: f64,
    ) -> f64 {
        let error = measured - target;
        let v = if stiffness > 0.0 && dt > 0.0 {
            self.alpha * area / (stiffness * dt) * error
        } else if error < 0.0 {
            -self.max_speed
        } else {
            0.0
        };
        v.clamp(-self.max_speed, self.max_speed)
    }

    /// The proportional speed of [`WallServo::outward_speed`] plus an integral term
    /// `integral`, m/s, which this call updates: each update adds the proportional
    /// speed over `integral_steps`. A wall that follows a specimen dilating at a
    /// steady rate needs a steady outward speed; the proportional law alone supplies
    /// it only from a standing stress error `v / G` (a few percent of the confining
    /// stress for the paper's specimen), while the integral term takes it over and
    /// brings the error back to zero. The term does not grow while the speed is
    /// capped (anti-windup), and it is off when `integral_steps` is 0.
    pub fn outward_speed_pi(
        &self,
        measured: f64,
        target: f64,
        area: f64,
        stiffness: f64,
        dt: f64,
        integral: &mut f64,
    ) -> f64 {
        let p = self.outward_speed(measured, target, area, stiffness, dt);
        if self.integral_steps <= 0.0 {
            return p;
        }
        let v = p + *integral;
        if v.abs() < self.max_speed {
            *integral += p / self.integral_steps;
        }
        (p + *integral).clamp(-self.max_speed, self.max_speed)
    }
}

/// The compression-positive normal stress on a wall, Pa: the normal component of
/// the force the particles exert on it (which points out of the domain, along
/// `-normal`) over its loaded area `area` (length times thickness).
pub fn wall_stress(wall: &WallState, area: f64) -> f64 {
    -(wall.force[0] * wall.normal[0] + wall.force[1] * wall.normal[1]) / area
}

/// What a servo-controlled wall of a [`Simulation`] holds the particles' push at.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Load {
    /// A compression-positive normal force, N.
    Force(f64),
    /// A compression-positive normal stress, Pa, over the wall's loaded area: its
    /// length (`span`) times the out-of-plane thickness.
    Stress {
        /// The stress, Pa.
        stress: f64,
        /// The wall's loaded length.
        span: Span,
    },
}

/// The loaded length of a wall under a stress target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Span {
    /// A fixed length, m.
    Fixed(f64),
    /// The current distance between two facing walls `(a, b)` (the walls bounding
    /// this one's sides, e.g. the lateral walls of a platen), along `a`'s normal:
    /// the length follows the specimen as those walls move.
    Between(usize, usize),
}

/// A servo on one wall of a [`Simulation`]: before each step the wall's velocity is
/// set along its normal by [`WallServo::outward_speed_pi`] from the force the
/// particles exert on it (the tangential velocity is zero), as the biaxial test's
/// walls are driven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallControl {
    /// The wall, by its index in the simulation.
    pub wall: usize,
    /// The target.
    pub load: Load,
    /// Gain factor, speed cap and integral time.
    pub servo: WallServo,
    /// The integral term's speed, m/s (state: carried by saves).
    pub integral: f64,
}

impl WallControl {
    /// Checks the control against `sim`'s walls; the error names the bad input.
    pub fn check(&self, sim: &Simulation) -> crate::Result<()> {
        let walls = sim.walls();
        let bad = |field: &'static str, value: String, reason: &'static str| {
            Err(DemError::InvalidParameter {
                field,
                value,
                reason,
            })
        };
        if self.wall >= walls.len() {
            return Err(DemError::IndexOutOfRange {
                what: "wall",
                index: self.wall,
                len: walls.len(),
            });
        }
        let s = &self.servo;
        if !(s.alpha.is_finite() && s.alpha > 0.0 && s.alpha <= 1.0) {
            return bad("servo.alpha", s.alpha.to_string(), "must be in (0, 1]");
        }
        if !(s.max_speed.is_finite() && s.max_speed > 0.0) {
            return bad(
                "servo.max_speed",
                s.max_speed.to_string(),
                "must be positive and finite, m/s",
            );
        }
        if !(s.integral_steps.is_finite() && s.integral_steps >= 0.0) {
            return bad(
                "servo.integral_steps",
                s.integral_steps.to_string(),
                "must be >= 0 (0: no integral term)",
            );
        }
        if !self.integral.is_finite() {
            return bad(
                "servo.integral",
                self.integral.to_string(),
                "must be finite",
            );
        }
        let target = match self.load {
            Load::Force(f) => f,
            Load::Stress { stress, span } => {
                match span {
                    Span::Fixed(l) if !(l.is_finite() && l > 0.0) => {
                        return bad(
                            "servo.length",
                            l.to_string(),
                            "must be positive and finite, m",
                        );
                    }
                    Span::Fixed(_) => {}
                    Span::Between(a, b) => {
                        let n = walls.len();
                        if a >= n || b >= n || a == b || a == self.wall || b == self.wall {
                            return bad(
                                "servo.between",
                                format!("({a}, {b}) of {n} walls"),
                                "two other walls, distinct, by index",
                            );
                        }
                        let (na, nb) = (walls[a].normal, walls[b].normal);
                        let dot = na[0] * nb[0] + na[1] * nb[1];
                        if dot > -1.0 + 1e-9 {
                            return bad(
                                "servo.between",
                                format!("({a}, {b}): normals {na:?} and {nb:?}"),
                                "the two walls must face each other (opposite normals)",
                            );
                        }
                    }
                }
                stress
            }
        };
        if !(target.is_finite() && target >= 0.0) {
            return bad(
                "servo.target",
                target.to_string(),
                "must be >= 0 and finite (compression positive)",
            );
        }
        Ok(())
    }

    /// The target as a compression-positive force, N, on `sim`'s walls now.
    pub fn target_force(&self, sim: &Simulation) -> f64 {
        match self.load {
            Load::Force(f) => f,
            Load::Stress { stress, span } => stress * span_length(sim, span) * sim.thickness(),
        }
    }

    /// The compression-positive normal force the particles exert on the wall now, N.
    pub fn measured_force(&self, sim: &Simulation) -> f64 {
        wall_stress(&sim.walls()[self.wall], 1.0)
    }

    /// Sets the wall's velocity for the next step.
    pub fn apply(&mut self, sim: &mut Simulation) -> crate::Result<()> {
        let target = self.target_force(sim);
        let wall = sim.walls()[self.wall];
        let measured = wall_stress(&wall, 1.0);
        let s = self.servo.outward_speed_pi(
            measured,
            target,
            1.0,
            wall.stiffness,
            sim.dt(),
            &mut self.integral,
        );
        sim.set_wall_velocity(self.wall, [-s * wall.normal[0], -s * wall.normal[1]])
    }
}

/// The length of `span` on `sim`'s walls now, m.
pub fn span_length(sim: &Simulation, span: Span) -> f64 {
    match span {
        Span::Fixed(l) => l,
        Span::Between(a, b) => {
            let w = sim.walls();
            let n = w[a].normal;
            let (pa, pb) = (w[a].point, w[b].point);
            ((pb[0] - pa[0]) * n[0] + (pb[1] - pa[1]) * n[1]).abs()
        }
    }
}

/// Steps `sim` `steps` times, the servos of `controls` setting their walls'
/// velocities before each step (in the order given), on a thread of rayon's pool as
/// [`Simulation::run`] does. Without controls it is [`Simulation::run`].
pub fn run_controlled(
    sim: &mut Simulation,
    controls: &mut [WallControl],
    steps: u64,
) -> crate::Result<()> {
    if controls.is_empty() {
        return sim.run(steps);
    }
    rayon::scope(|_| {
        for _ in 0..steps {
            for c in controls.iter_mut() {
                c.apply(sim)?;
            }
            sim.step()?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gain_removes_alpha_of_the_error_and_is_capped() {
        let s = WallServo {
            alpha: 0.5,
            max_speed: 1.0,
            integral_steps: 0.0,
        };
        // k v dt / A is the stress change the wall's springs give in one step.
        let (area, k, dt) = (0.67, 1e9, 1e-5);
        let v = s.outward_speed(310e3, 300e3, area, k, dt);
        assert!((k * v * dt / area - 0.5 * 10e3).abs() < 1e-6);
        assert_eq!(s.outward_speed(1e9, 0.0, area, k, dt), 1.0);
        assert_eq!(s.outward_speed(0.0, 3e5, area, 0.0, dt), -1.0);
        assert_eq!(s.outward_speed(3e5, 3e5, area, 0.0, dt), 0.0);
        let mut i = 0.0;
        assert_eq!(s.outward_speed_pi(310e3, 300e3, area, k, dt, &mut i), v);
        assert_eq!(i, 0.0, "off when integral_steps is 0");
    }

    #[test]
    fn integral_term_removes_the_standing_error_of_a_steady_drift() {
        // A wall whose stress rises by `kw * drift * dt / A` each step unless it backs
        // off at the drift speed (a specimen dilating at `drift`). The proportional
        // law settles at the error `drift / G`; with the integral term the error
        // decays to zero.
        let (area, k, dt, drift) = (1.0, 1e9, 1e-5, 0.25);
        let run = |integral_steps: f64| {
            let s = WallServo {
                alpha: 0.5,
                max_speed: 10.0,
                integral_steps,
            };
            let (mut sigma, mut i) = (300e3, 0.0);
            for _ in 0..20_000 {
                let v = s.outward_speed_pi(sigma, 300e3, area, k, dt, &mut i);
                sigma += k * (drift - v) * dt / area;
            }
            sigma - 300e3
        };
        let g = 0.5 * area / (k * dt);
        let p_error = run(0.0);
        assert!((p_error - drift / g).abs() < 1e-6 * drift / g, "{p_error}");
        let pi_error = run(200.0);
        assert!(pi_error.abs() < 1e-9 * p_error, "{pi_error} vs {p_error}");
    }

    #[test]
    fn integral_term_does_not_wind_up_while_capped() {
        let s = WallServo {
            alpha: 0.5,
            max_speed: 0.1,
            integral_steps: 10.0,
        };
        let mut i = 0.0;
        for _ in 0..1000 {
            let v = s.outward_speed_pi(1e9, 3e5, 1.0, 1e9, 1e-5, &mut i);
            assert_eq!(v, 0.1);
        }
        assert!(i < 0.1 / 10.0 + 1e-12, "{i}");
    }
}
