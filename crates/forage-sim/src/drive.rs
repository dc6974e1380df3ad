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

/// Integral state of the two wheel speed controllers: the accumulated force (N)
/// of each wheel that holds its speed under a steady load.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriveIntegral {
    /// Left wheel (N).
    pub left: f64,
    /// Right wheel (N).
    pub right: f64,
}

/// Wheel forces that drive the body from its current velocity (forward `v_fwd`,
/// sideways `v_lat` (m/s), spin `omega` (rad/s)) toward the wheel speeds
/// `(vl, vr)`, within the traction limits.
///
/// Each wheel has its own PI speed loop, as on a real robot's motor controller:
/// the wheel's ground speed (v ∓ ω·b/2) is driven to its command with time
/// constant `drive_time_constant` (proportional part, half the robot's mass per
/// wheel), and the integral part (time `drive_integral_time`, 0 = none) adds the
/// force a steady load (a box being pushed) needs. Each wheel pushes at most
/// `max_drive_force / 2`; while a wheel is at its limit its integral is frozen
/// (no wind-up). Sideways slip is cancelled in one step, up to
/// `max_lateral_force` (the non-holonomic constraint).
///
/// *Why per wheel:* the first model ran one PI loop on forward speed and one on
/// spin, sharing the force budget. A robot pushing a box then had its forward
/// integral at the limit, the spin loop got what was left (about 0.04 N·m
/// against 0.07 N·m of contact friction at the box) and it could not turn away:
/// it drove the box straight into a wall while its target lay behind it. With a
/// loop per wheel the wheel commanded slow stops pushing, as on a real robot, and
/// the robot turns (docs/DESIGN-DECISIONS.md).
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
    let tau = cfg.drive_time_constant.max(dt);
    let half_b = cfg.wheel_base / 2.0;
    let f_max = cfg.max_drive_force / 2.0;
    let k = if cfg.drive_integral_time > 0.0 {
        dt / cfg.drive_integral_time.max(dt)
    } else {
        0.0
    };
    let wheel = |target: f64, actual: f64, acc: &mut f64| {
        let p = 0.5 * cfg.mass * (target - actual) / tau;
        let i = *acc + p * k;
        let want = p + i;
        let f = want.clamp(-f_max, f_max);
        if f == want {
            *acc = i;
        }
        f
    };
    let f_l = wheel(vl, v_fwd - omega * half_b, &mut integral.left);
    let f_r = wheel(vr, v_fwd + omega * half_b, &mut integral.right);
    let lateral = (-cfg.mass * v_lat / dt).clamp(-cfg.max_lateral_force, cfg.max_lateral_force);
    WheelForces {
        forward: f_l + f_r,
        lateral,
        torque: (f_r - f_l) * half_b,
    }
}

/// The wheels' force (world frame, N) and torque (N·m) on a robot this step, from
/// its noisy wheel speeds `(vl, vr)` and its state `(vx, vy, ω, θ)` before the step.
///
/// The torque is predicted first, to get the spin over the step: the body frame for
/// the forces is the heading at mid-step, which is the direction of the exact chord
/// of equation (1). Both engines call this, so they drive with the same model;
/// `sin_cos` is the engine's (the library's on rapier, a cheaper one on the fast
/// engine).
pub fn body_forces(
    rc: &RobotConfig,
    dt: f64,
    (vl, vr): (f64, f64),
    (vx, vy, omega, theta): (f64, f64, f64, f64),
    integral: &mut DriveIntegral,
    sin_cos: fn(f64) -> (f64, f64),
) -> (f64, f64, f64) {
    let (_, w_t) = wheels_to_twist(vl, vr, rc.wheel_base);
    let tau = rc.drive_time_constant.max(dt);
    let w_pred = omega + (w_t - omega) * (dt / tau);
    let phi = theta + 0.5 * w_pred * dt;
    let (s, c) = sin_cos(phi);
    let v_fwd = vx * c + vy * s;
    let v_lat = -vx * s + vy * c;
    let f = wheel_forces(rc, dt, vl, vr, v_fwd, v_lat, omega, integral);
    let fx = f.forward * c - f.lateral * s;
    let fy = f.forward * s + f.lateral * c;
    (fx, fy, f.torque)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_wheel_pushes_only_toward_its_own_command() {
        let cfg = RobotConfig::default();
        let dt = 1.0 / 60.0;
        let b2 = cfg.wheel_base / 2.0;
        // At rest, left wheel commanded 0 and right 0.2 m/s: only the right pushes.
        let mut acc = DriveIntegral::default();
        let f = wheel_forces(&cfg, dt, 0.0, 0.2, 0.0, 0.0, 0.0, &mut acc);
        assert!(acc.left == 0.0 && acc.right > 0.0, "{acc:?}");
        assert!((f.torque - f.forward * b2).abs() < 1e-12, "{f:?}");
        // Moving straight at 0.1 m/s, commanded (0.1, 0.3): the left wheel is at
        // its speed, so all the force (and turning torque) comes from the right.
        let mut acc = DriveIntegral::default();
        let f = wheel_forces(&cfg, dt, 0.1, 0.3, 0.1, 0.0, 0.0, &mut acc);
        assert!(f.forward > 0.0 && (f.torque - f.forward * b2).abs() < 1e-12);
        // Each wheel is limited to half the drive force; the integral does not wind up.
        // (A 3 N robot: the 1.95 N a wheel asks for here is then above its limit.)
        let cfg = RobotConfig {
            max_drive_force: 3.0,
            ..cfg
        };
        let mut acc = DriveIntegral::default();
        let f = wheel_forces(&cfg, dt, -0.3, 0.3, 0.0, 0.0, 0.0, &mut acc);
        let lim = cfg.max_drive_force / 2.0;
        assert!(f.forward.abs() < 1e-12 && (f.torque - 2.0 * lim * b2).abs() < 1e-12);
        assert_eq!(acc, DriveIntegral::default());
    }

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
