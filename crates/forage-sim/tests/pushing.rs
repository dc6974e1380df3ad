//! Pushing: a robot moves a box, heavier boxes move less, a box left alone stops.
mod common;
use forage_sim::{PhysicsEngine, Pose, World};

/// A robot 0.2 m behind a box drives forward at `v` for `secs`; returns (world,
/// box displacement along x).
fn push(e: PhysicsEngine, mass: f64, v: f64, secs: f64) -> (World, f64) {
    push_with(common::quiet_on(e), mass, v, secs)
}

fn push_with(cfg: forage_sim::WorldConfig, mass: f64, v: f64, secs: f64) -> (World, f64) {
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(-1.0, 0.0, 0.0));
    let b = w.add_box(Pose::new(-0.6, 0.0, 0.0), 0.2, mass);
    w.set_wheel_speeds(r, v, v);
    for _ in 0..(secs / w.dt()).round() as usize {
        w.step();
    }
    let d = w.box_pose(b).x + 0.6;
    (w, d)
}

fn robot_driving_into_box_moves_it(e: PhysicsEngine) {
    let (w, d) = push(e, 1.0, 0.3, 4.0);
    eprintln!("1 kg box pushed {d:.3} m in 4 s");
    // The robot reaches the box after ~0.7 s; the box must then move a good part of
    // what the robot would cover free (0.3 m/s × 3.3 s ≈ 1 m), and stay on course.
    assert!(d > 0.3, "box moved only {d} m");
    assert!(w.box_pose(forage_sim::BoxId(0)).y.abs() < 0.05);
}

fn lone_pusher_keeps_its_speed_within_its_force_limit(e: PhysicsEngine) {
    // 1 kg box: floor friction 2.45 N < 5.7 N of drive force. The PI wheel loop holds
    // the commanded 0.15 m/s under that load; a proportional loop alone cannot even
    // start the box (0.65 kg × 0.15 m/s / 0.05 s = 1.95 N < 2.45 N).
    let secs = 6.0;
    let (w, d) = push(e, 1.0, 0.15, secs);
    let (vx, _, _) = w.box_velocity(forage_sim::BoxId(0));
    eprintln!("PI: box moved {d:.3} m, speed {vx:.3} m/s");
    assert!(
        vx > 0.135 && vx < 0.16,
        "box speed {vx} m/s, commanded 0.15"
    );
    let mut p_only = common::quiet_on(e);
    p_only.robot.drive_integral_time = 0.0;
    let (w, d_p) = push_with(p_only, 1.0, 0.15, secs);
    let (vx_p, _, _) = w.box_velocity(forage_sim::BoxId(0));
    eprintln!("P only: box moved {d_p:.3} m, speed {vx_p:.3} m/s");
    assert!(vx_p < 0.05 && d_p < 0.5 * d, "P-only {d_p} m vs PI {d} m");
}

fn heavier_box_moves_less(e: PhysicsEngine) {
    let (_, d_light) = push(e, 0.5, 0.3, 4.0);
    let (_, d_heavy) = push(e, 2.0, 0.3, 4.0);
    eprintln!("0.5 kg: {d_light:.3} m, 2 kg: {d_heavy:.3} m");
    assert!(d_light > 0.3, "the light box should move: {d_light}");
    // A slope, not a wall: one robot's 5.7 N moves 2 kg (4.9 N of friction)
    // more slowly, but it moves it (with the earlier 3 N it could not).
    assert!(
        d_heavy < 0.95 * d_light && d_heavy > 0.5 * d_light,
        "2 kg {d_heavy} m vs 0.5 kg {d_light} m"
    );
}

fn pushed_box_comes_to_rest(e: PhysicsEngine) {
    let (mut w, _) = push(e, 1.0, 0.3, 3.0);
    let b = forage_sim::BoxId(0);
    let r = forage_sim::RobotId(0);
    assert!(
        w.box_velocity(b).0 > 0.05,
        "box should be moving: {:?}",
        w.box_velocity(b)
    );
    // Back off: the box slides on alone and must stop within μ·g deceleration
    // (v²/(2μg) ≈ 2 cm from 0.3 m/s) and stay put.
    w.set_wheel_speeds(r, -0.3, -0.3);
    for _ in 0..60 {
        w.step();
    }
    let p0 = w.box_pose(b);
    let (vx, vy, om) = w.box_velocity(b);
    assert!(
        vx.hypot(vy) < 1e-6 && om.abs() < 1e-6,
        "box still moving: {vx} {vy} {om}"
    );
    for _ in 0..120 {
        w.step();
    }
    let p1 = w.box_pose(b);
    assert!((p1.x - p0.x).hypot(p1.y - p0.y) < 1e-5 && (p1.theta - p0.theta).abs() < 1e-5);
}

fn spinning_box_stops(e: PhysicsEngine) {
    // A robot hits a box off-centre: the box turns, and its spin dies out alone.
    let cfg = common::quiet_on(e);
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(-1.0, 0.08, 0.0));
    let b = w.add_box(Pose::new(-0.6, 0.0, 0.0), 0.2, 0.5);
    w.set_wheel_speeds(r, 0.3, 0.3);
    for _ in 0..120 {
        w.step();
    }
    w.set_wheel_speeds(r, -0.3, -0.3);
    for _ in 0..30 {
        w.step();
    }
    w.set_wheel_speeds(r, 0.0, 0.0);
    let turned = w.box_pose(b).theta.abs();
    for _ in 0..120 {
        w.step();
    }
    let (_, _, om) = w.box_velocity(b);
    assert!(
        turned > 0.01,
        "an off-centre push should turn the box: {turned}"
    );
    assert!(om.abs() < 1e-6, "spin {om}");
}

/// `n` robots side by side behind a 0.4 m box of `mass` kg drive at 0.15 m/s
/// for 6 s; the box's displacement along x.
fn team_push(e: PhysicsEngine, n: usize, mass: f64) -> f64 {
    let cfg = common::quiet_on(e);
    let mut w = World::new(&cfg);
    let b = w.add_box(Pose::new(-0.5, 0.0, 0.0), 0.4, mass);
    for k in 0..n {
        let y = 0.22 * (k as f64 - (n - 1) as f64 / 2.0);
        let r = w.add_robot(Pose::new(-0.85, y, 0.0));
        w.set_wheel_speeds(r, 0.15, 0.15);
    }
    for _ in 0..360 {
        w.step();
    }
    w.box_pose(b).x + 0.5
}

fn two_robots_push_what_one_cannot(e: PhysicsEngine) {
    // Floor friction 0.25 × 3 kg × g = 7.4 N: more than one robot's 5.7 N, less
    // than two robots' 11.4 N. One robot only makes the box creep (explicit
    // friction, see the model notes); two push it at nearly their commanded speed.
    let one = team_push(e, 1, 3.0);
    let two = team_push(e, 2, 3.0);
    eprintln!("{e:?}: one robot {one:.3} m, two {two:.3} m in 6 s");
    assert!(two > 0.6, "two robots moved the box only {two} m");
    assert!(one < 0.25 * two, "one robot {one} m vs two {two} m");
}

/// A robot pushing a 1 kg box at walking pace, commanded to turn hard (its
/// target behind it), heading change after `secs`.
fn turn_while_pushing(cfg: forage_sim::WorldConfig, secs: f64) -> f64 {
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(-1.0, 0.0, 0.0));
    w.add_box(Pose::new(-0.8, 0.0, 0.0), 0.2, 1.0);
    for _ in 0..(secs / w.dt()).round() as usize {
        // What Table 1 commands with the box ahead and the target behind:
        // "front is emer → vtrans medium", "dist far → high", "ang farl → hright".
        w.set_command(r, 0.17, -1.2);
        w.step();
    }
    let t = w.robot_pose(r).theta;
    t.sin().atan2(t.cos()).abs()
}

fn robot_pushing_a_box_can_still_turn_away(e: PhysicsEngine) {
    // The bug this guards against: with robot–box friction 0.3 a robot in this
    // state stayed locked on the box face (heading within 0.15 rad for 6 s) and
    // drove the box into the wall while its target lay behind it.
    let turned = turn_while_pushing(common::quiet_on(e), 2.0);
    eprintln!("turned {turned:.2} rad in 2 s");
    assert!(turned > 1.0, "robot turned only {turned} rad while pushing");
    // The earlier, weaker robot (3 N) locks at friction 0.3: the state the fix
    // is about (5.7 N of drive turns even there).
    let mut sticky = common::quiet_on(e);
    sticky.physics.contact_friction = 0.3;
    sticky.robot.max_drive_force = 3.0;
    let locked = turn_while_pushing(sticky, 2.0);
    eprintln!("with friction 0.3: turned {locked:.2} rad in 2 s");
    assert!(locked < 0.3, "friction 0.3 should lock the turn: {locked}");
}

fn push_speed_falls_with_mass_and_rises_with_robots(e: PhysicsEngine) {
    // The paper's finding (Table 2): a 3-robot swarm still delivers 2 kg boxes.
    // Here: one robot holds its commanded speed up to the 2.45 N of a 1 kg box;
    // a heavier box is slower, more robots are faster, and three robots push
    // 2 kg (4.9 N of friction) at most of their commanded 0.15 m/s (0.9 m in 6 s).
    let masses = [0.5, 1.0, 1.5, 2.0, 3.0];
    let d: Vec<Vec<f64>> = (1..=3)
        .map(|n| masses.iter().map(|&m| team_push(e, n, m)).collect())
        .collect();
    for (n, row) in d.iter().enumerate() {
        eprintln!(
            "{e:?}: {} robot(s): {row:.3?} m in 6 s for {masses:?} kg",
            n + 1
        );
    }
    for (n, row) in d.iter().enumerate() {
        for k in 1..masses.len() {
            assert!(row[k] <= row[k - 1] + 0.02, "{} robots: {row:?}", n + 1);
        }
    }
    for k in 0..masses.len() {
        assert!(
            d[1][k] >= d[0][k] - 0.02 && d[2][k] >= d[1][k] - 0.02,
            "{masses:?}: {d:?}"
        );
    }
    assert!(d[0][1] > 0.8, "one robot, 1 kg: {} m", d[0][1]);
    assert!(d[2][3] > 0.7, "three robots, 2 kg: {} m", d[2][3]);
    assert!(
        d[0][4] < 0.25 * d[1][4],
        "3 kg: one {} m, two {} m",
        d[0][4],
        d[1][4]
    );
}

on_both_engines!(
    push_speed_falls_with_mass_and_rises_with_robots,
    two_robots_push_what_one_cannot,
    robot_driving_into_box_moves_it,
    lone_pusher_keeps_its_speed_within_its_force_limit,
    heavier_box_moves_less,
    pushed_box_comes_to_rest,
    spinning_box_stops,
    robot_pushing_a_box_can_still_turn_away
);
