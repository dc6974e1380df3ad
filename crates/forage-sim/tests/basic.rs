//! Smoke test: a world builds, a robot drives forward, a scan sees the wall.
mod common;
use forage_sim::{PhysicsEngine, Pose, World};

fn robot_drives_forward_and_sees_wall(e: PhysicsEngine) {
    let cfg = common::quiet_on(e);
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    w.set_command(r, 0.2, 0.0);
    for _ in 0..120 {
        w.step();
    }
    let p = w.robot_pose(r);
    eprintln!("pose after 2 s: {p:?}");
    assert!(p.x > 0.3 && p.x < 0.41, "x = {}", p.x);
    assert!(p.y.abs() < 1e-3);
    let mut scan = [0.0; 13];
    w.scan(r, &mut scan);
    // Beam 6 points straight ahead at the east wall (x = 2.5).
    assert!((scan[6] - (2.5 - p.x)).abs() < 1e-3, "scan = {scan:?}");
}

on_both_engines!(robot_drives_forward_and_sees_wall);
