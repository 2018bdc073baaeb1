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

    /// The velocity vector for `wall`: the outward speed along `-normal`.
    pub fn wall_velocity(
        &self,
        wall: &WallState,
        measured: f64,
        target: f64,
        area: f64,
        dt: f64,
    ) -> [f64; 2] {
        let s = self.outward_speed(measured, target, area, wall.stiffness, dt);
        [-s * wall.normal[0], -s * wall.normal[1]]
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
        };
        // k v dt / A is the stress change the wall's springs give in one step.
        let (area, k, dt) = (0.67, 1e9, 1e-5);
        let v = s.outward_speed(310e3, 300e3, area, k, dt);
        assert!((k * v * dt / area - 0.5 * 10e3).abs() < 1e-6);
        assert_eq!(s.outward_speed(1e9, 0.0, area, k, dt), 1.0);
        assert_eq!(s.outward_speed(0.0, 3e5, area, 0.0, dt), -1.0);
        assert_eq!(s.outward_speed(3e5, 3e5, area, 0.0, dt), 0.0);
    }
}
