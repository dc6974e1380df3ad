//! Differential drive: commands → wheel speeds, and the force-limited wheel model
//! that turns wheel speeds into forces on a dynamic body.
//!
//! Kinematics (the paper's equation (1)): v = (v_l + v_r)/2, ω = (v_r − v_l)/b, with
//! b the wheel base. The dynamic model tracks that target with bounded wheel forces,
//! so a robot that is blocked (by a wall, a heavy box) really stalls.
use crate::config::RobotConfig;

/// Wheel speeds (m/s) for a commanded translation `vtrans` (m/s) and rotation `vrot`
/// (rad/s, counter-clockwise positive), clipped to `max_wheel_speed`.
///
/// Turning has priority: the rotational part is clipped first (to ±max on each
/// wheel), then the translation is reduced until both wheels are within the limit.
/// So an avoidance turn is never weakened by a high forward command; the robot slows
/// down instead. NaN inputs are treated as 0 (the robot stops).
pub fn command_to_wheels(
    vtrans: f64,
    vrot: f64,
    wheel_base: f64,
    max_wheel_speed: f64,
) -> (f64, f64) {
    let v = if vtrans.is_finite() { vtrans } else { 0.0 };
    let w = if vrot.is_finite() { vrot } else { 0.0 };
    let vmax = max_wheel_speed;
    let turn = (w * wheel_base / 2.0).clamp(-vmax, vmax);
    let room = vmax - turn.abs();
    let v = v.clamp(-room, room);
    (v - turn, v + turn)
}

/// Robot speeds (v, ω) for wheel speeds (v_l, v_r): v = (v_l+v_r)/2, ω = (v_r−v_l)/b.
pub fn wheels_to_twist(vl: f64, vr: f64, wheel_base: f64) -> (f64, f64) {
    ((vl + vr) / 2.0, (vr - vl) / wheel_base)
}

/// The forces the wheels put on the body in one step, in the body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelForces {
    /// Along the heading (N).
    pub forward: f64,
    /// Perpendicular to the heading, to the left (N).
    pub lateral: f64,
    /// About the vertical axis, counter-clockwise (N·m).
    pub torque: f64,
}

/// Moment of inertia of the robot disc (kg·m²), uniform density.
pub fn robot_inertia(cfg: &RobotConfig) -> f64 {
    0.5 * cfg.mass * cfg.radius * cfg.radius
}

/// Integral state of the wheel speed controller: the accumulated forward force (N)
/// and torque (N·m) that hold the speed under a steady load.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveIntegral {
    /// Forward force (N).
    pub forward: f64,
    /// Torque (N·m).
    pub torque: f64,
}

/// Wheel forces that drive the body from its current velocity (forward `v_fwd`,
/// sideways `v_lat` (m/s), spin `omega` (rad/s)) toward the twist of the wheel speeds
/// `(vl, vr)`, within the traction limits.
///
/// Forward speed and spin follow a PI speed loop: the proportional part drives the
/// error to zero with time constant `drive_time_constant`; the integral part
/// (time `drive_integral_time`, 0 = none) adds the force a steady load (a box being
/// pushed) needs, as a real motor controller does, so a loaded robot keeps its speed
/// until its force limit. Each wheel pushes at most `max_drive_force / 2`, so
/// full-speed turning and full forward force share one budget as on a real robot;
/// while a wheel is at its limit the integral is frozen (no wind-up). Sideways slip
/// is cancelled in one step, up to `max_lateral_force` (the non-holonomic constraint).
#[allow(clippy::too_many_arguments)]
pub fn wheel_forces(
    cfg: &RobotConfig,
    dt: f64,
    vl: f64,
    vr: f64,
    v_fwd: f64,
    v_lat: f64,
    omega: f64,
    integral: &mut DriveIntegral,
) -> WheelForces {
    let (v_t, w_t) = wheels_to_twist(vl, vr, cfg.wheel_base);
    let tau = cfg.drive_time_constant.max(dt);
    let inertia = robot_inertia(cfg);
    let f_p = cfg.mass * (v_t - v_fwd) / tau;
    let t_p = inertia * (w_t - omega) / tau;
    let (f_i, t_i) = if cfg.drive_integral_time > 0.0 {
        let k = dt / cfg.drive_integral_time.max(dt);
        (integral.forward + f_p * k, integral.torque + t_p * k)
    } else {
        (0.0, 0.0)
    };
    let f_want = f_p + f_i;
    let t_want = t_p + t_i;
    // Split into the two wheels (torque = (F_r − F_l)·b/2), clip each, recombine.
    let half_b = cfg.wheel_base / 2.0;
    let f_max = cfg.max_drive_force / 2.0;
    let r_want = f_want / 2.0 + t_want / (2.0 * half_b);
    let l_want = f_want / 2.0 - t_want / (2.0 * half_b);
    let f_r = r_want.clamp(-f_max, f_max);
    let f_l = l_want.clamp(-f_max, f_max);
    if f_r == r_want && f_l == l_want {
        integral.forward = f_i;
        integral.torque = t_i;
    }
    let lateral = (-cfg.mass * v_lat / dt).clamp(-cfg.max_lateral_force, cfg.max_lateral_force);
    WheelForces {
        forward: f_l + f_r,
        lateral,
        torque: (f_r - f_l) * half_b,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clipping_keeps_turn_and_limits() {
        let (vl, vr) = command_to_wheels(1.0, 0.0, 0.16, 0.3);
        assert_eq!((vl, vr), (0.3, 0.3));
        // Full turn request leaves no room for translation.
        let (vl, vr) = command_to_wheels(0.3, 10.0, 0.16, 0.3);
        assert!((vl + 0.3).abs() < 1e-12 && (vr - 0.3).abs() < 1e-12);
        // Within limits: exact inverse of wheels_to_twist.
        let (vl, vr) = command_to_wheels(0.1, 0.5, 0.16, 0.3);
        let (v, w) = wheels_to_twist(vl, vr, 0.16);
        assert!((v - 0.1).abs() < 1e-12 && (w - 0.5).abs() < 1e-12);
        assert_eq!(
            command_to_wheels(f64::NAN, f64::INFINITY, 0.16, 0.3),
            (0.0, 0.0)
        );
    }
}
