//! Servo control of walls: a wall moves along its normal so that the stress the
//! particles exert on it approaches a target (SPEC section 2, biaxial test).

use crate::state::WallState;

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
