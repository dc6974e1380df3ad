//! With noise off and nothing touching, a robot follows the paper's equation (1)
//! once the wheel controller's short start-up transient is over.
//!
//! Method: drive from rest with constant wheel speeds for `T0` = 1.5 s (30 time
//! constants of the wheel controller's proportional part, 7.5 of its integral
//! part, whose small overshoot must have died out), take that pose as the start, predict the
//! pose `T` = 5 s later with equation (1) from the commanded wheel speeds, and
//! compare with the simulation. Tolerance: 5 mm in position, 0.005 rad in heading
//! over 5 s, i.e. 0.5 % of a 1 m path (rapier runs in f32; observed errors are
//! 0.02–2.5 mm and 0.01–1.5 mrad).
mod common;
use forage_sim::{drive, PhysicsEngine, Pose, World};

const T0: f64 = 1.5;
const T: f64 = 5.0;
const POS_TOL: f64 = 5e-3;
const ANG_TOL: f64 = 5e-3;

/// Equation (1): the pose after `dt` of constant (v, ω) from `p`.
fn equation_1(p: Pose, v: f64, w: f64, dt: f64) -> Pose {
    if w.abs() < 1e-12 {
        return Pose::new(
            p.x + v * dt * p.theta.cos(),
            p.y + v * dt * p.theta.sin(),
            p.theta,
        );
    }
    let r = v / w;
    let (icc_x, icc_y) = (p.x - r * p.theta.sin(), p.y + r * p.theta.cos());
    let (s, c) = (w * dt).sin_cos();
    let (dx, dy) = (p.x - icc_x, p.y - icc_y);
    Pose::new(
        c * dx - s * dy + icc_x,
        s * dx + c * dy + icc_y,
        p.theta + w * dt,
    )
}

/// Simulated vs equation (1); returns (position error m, heading error rad).
fn compare(e: PhysicsEngine, vl: f64, vr: f64, start: Pose) -> (f64, f64) {
    let cfg = common::quiet_on(e);
    let mut w = World::new(&cfg);
    let r = w.add_robot(start);
    w.set_wheel_speeds(r, vl, vr);
    let n0 = (T0 / w.dt()).round() as usize;
    let n = (T / w.dt()).round() as usize;
    for _ in 0..n0 {
        w.step();
    }
    let p0 = w.robot_pose(r);
    for _ in 0..n {
        w.step();
    }
    let p1 = w.robot_pose(r);
    let (v, om) = drive::wheels_to_twist(vl, vr, cfg.robot.wheel_base);
    let want = equation_1(p0, v, om, n as f64 * w.dt());
    let e_pos = (p1.x - want.x).hypot(p1.y - want.y);
    let e_ang = common::ang_diff(p1.theta, want.theta).abs();
    eprintln!("{e:?} vl={vl} vr={vr}: sim {p1:?} eq(1) {want:?}: {e_pos:.2e} m, {e_ang:.2e} rad");
    (e_pos, e_ang)
}

fn check(e: PhysicsEngine, vl: f64, vr: f64, start: Pose) {
    let (e_pos, e_ang) = compare(e, vl, vr, start);
    assert!(e_pos < POS_TOL, "position error {e_pos} m ≥ {POS_TOL} m");
    assert!(e_ang < ANG_TOL, "heading error {e_ang} rad ≥ {ANG_TOL} rad");
}

fn straight_line(e: PhysicsEngine) {
    // 0.25 m/s for 5 s from (−1.5, −0.5) heading 30°: stays inside the arena.
    check(e, 0.25, 0.25, Pose::new(-1.5, -0.5, 30f64.to_radians()));
}

fn spin_in_place(e: PhysicsEngine) {
    check(e, -0.2, 0.2, Pose::new(0.3, -0.2, 1.0));
    check(e, 0.3, -0.3, Pose::new(0.0, 0.0, -2.0));
}

fn pivot_on_one_wheel(e: PhysicsEngine) {
    // v_l = 0: rotation about the left wheel (R = b/2).
    check(e, 0.0, 0.2, Pose::new(0.5, 0.5, 0.0));
    check(e, 0.15, 0.0, Pose::new(-0.5, 0.5, 2.0));
}

fn general_arc(e: PhysicsEngine) {
    // R = (b/2)(vr+vl)/(vr−vl) = 0.08·0.4/0.1 = 0.32 m.
    check(e, 0.15, 0.25, Pose::new(0.0, 0.0, 0.5));
    check(e, 0.3, 0.1, Pose::new(0.2, -0.3, -1.0));
}

fn transient_is_short(e: PhysicsEngine) {
    // After T0 the speed must be the commanded one (the comparison above relies on it).
    let cfg = common::quiet_on(e);
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    w.set_wheel_speeds(r, 0.3, 0.3);
    for _ in 0..(T0 / w.dt()) as usize {
        w.step();
    }
    let (vx, vy, om) = w.robot_velocity(r);
    assert!(
        (vx - 0.3).abs() < 1e-3 && vy.abs() < 1e-4 && om.abs() < 1e-4,
        "{vx} {vy} {om}"
    );
}

on_both_engines!(
    straight_line,
    spin_in_place,
    pivot_on_one_wheel,
    general_arc,
    transient_is_short
);
