//! LiDAR against analytic distances (noise off), beam sides, range limit.
mod common;
use forage_sim::{Pose, World, PAPER_LIDAR_ANGLES_DEG};
use std::f64::consts::FRAC_PI_4;

const TOL: f64 = 1e-4; // m; rapier is f32 (~1e-7 relative), so 0.1 mm is generous

/// Distance from (x, y) along direction `a` to the inside of an axis-aligned arena.
fn to_wall(x: f64, y: f64, a: f64, hw: f64, hh: f64) -> f64 {
    let (dx, dy) = (a.cos(), a.sin());
    let mut t = f64::INFINITY;
    if dx > 1e-12 {
        t = t.min((hw - x) / dx);
    }
    if dx < -1e-12 {
        t = t.min((-hw - x) / dx);
    }
    if dy > 1e-12 {
        t = t.min((hh - y) / dy);
    }
    if dy < -1e-12 {
        t = t.min((-hh - y) / dy);
    }
    t
}

fn scan_of(w: &mut World, r: forage_sim::RobotId) -> [f64; 13] {
    let mut s = [f64::NAN; 13];
    w.scan(r, &mut s);
    s
}

#[test]
fn walls_match_analytic_distances() {
    let cfg = common::quiet();
    for pose in [
        Pose::new(0.0, 0.0, 0.0),
        Pose::new(1.2, -0.7, 2.3),
        Pose::new(-2.0, 1.9, -0.4),
    ] {
        let mut w = World::new(&cfg);
        let r = w.add_robot(pose);
        let s = scan_of(&mut w, r);
        for (i, deg) in PAPER_LIDAR_ANGLES_DEG.iter().enumerate() {
            let a = pose.theta - deg.to_radians();
            let want = to_wall(pose.x, pose.y, a, 2.5, 2.5).min(4.0);
            assert!(
                (s[i] - want).abs() < TOL,
                "pose {pose:?} beam {i}: {} vs {want}",
                s[i]
            );
        }
    }
}

#[test]
fn box_distance_axis_aligned_and_rotated() {
    let cfg = common::quiet();
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    let b = w.add_box(Pose::new(1.0, 0.0, 0.0), 0.2, 1.0);
    let s = scan_of(&mut w, r);
    assert!((s[6] - 0.9).abs() < TOL, "face: {}", s[6]);
    // Rotated 45°: the ray meets the corner at 1 − 0.1·√2.
    w.set_box_pose(b, Pose::new(1.0, 0.0, FRAC_PI_4));
    let s = scan_of(&mut w, r);
    let want = 1.0 - 0.1 * 2f64.sqrt();
    assert!((s[6] - want).abs() < TOL, "corner: {} vs {want}", s[6]);
    // Beams that miss the box see the wall.
    assert!((s[1] - 2.5).abs() < TOL);
}

#[test]
fn other_robot_distance_and_never_self() {
    let cfg = common::quiet();
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    let _other = w.add_robot(Pose::new(0.0, 1.0, 0.0));
    let s = scan_of(&mut w, r);
    // Beam 1 is paper −90° = +90° CCW: straight up, to the other robot's surface.
    assert!((s[1] - 0.9).abs() < TOL, "{}", s[1]);
    // Nothing reads its own body (0 or the radius).
    assert!(s.iter().all(|&d| d > 0.5), "{s:?}");
}

#[test]
fn beam0_left_beam12_right() {
    let cfg = common::quiet();
    for heading in [0.0, 1.0, -2.5] {
        let mut w = World::new(&cfg);
        let r = w.add_robot(Pose::new(0.0, 0.0, heading));
        // A box 0.6 m away on the robot's left (CCW of the heading), at 105°.
        let a = heading + 105f64.to_radians();
        let b = w.add_box(Pose::new(0.6 * a.cos(), 0.6 * a.sin(), a), 0.2, 1.0);
        let s = scan_of(&mut w, r);
        assert!(
            (s[0] - 0.5).abs() < TOL,
            "heading {heading}: left box, beam 0 = {}",
            s[0]
        );
        assert!(
            s[12] > 1.5,
            "beam 12 should not see a box on the left: {}",
            s[12]
        );
        // Now on the right, at −105°.
        let a = heading - 105f64.to_radians();
        w.set_box_pose(b, Pose::new(0.6 * a.cos(), 0.6 * a.sin(), a));
        let s = scan_of(&mut w, r);
        assert!(
            (s[12] - 0.5).abs() < TOL,
            "heading {heading}: right box, beam 12 = {}",
            s[12]
        );
        assert!(
            s[0] > 1.5,
            "beam 0 should not see a box on the right: {}",
            s[0]
        );
        let (left, right) = (s[..4].iter(), s[9..].iter());
        let (left, right) = (
            left.copied().fold(f64::INFINITY, f64::min),
            right.copied().fold(f64::INFINITY, f64::min),
        );
        assert!((right - 0.5).abs() < TOL && left > 1.5);
    }
}

#[test]
fn beyond_range_reads_max() {
    let mut cfg = common::quiet();
    cfg.arena.width = 10.0;
    cfg.arena.height = 10.0;
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.3));
    let s = scan_of(&mut w, r);
    assert!(
        s.iter().all(|&d| d == 4.0),
        "walls at ≥ 5 m must read 4.0: {s:?}"
    );
    // A wall just inside the range is seen.
    w.set_robot_pose(r, Pose::new(1.5, 0.0, 0.0));
    let s = scan_of(&mut w, r);
    assert!((s[6] - 3.5).abs() < TOL, "{}", s[6]);
}

#[test]
fn removed_box_is_not_seen() {
    let cfg = common::quiet();
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    let b = w.add_box(Pose::new(1.0, 0.0, 0.0), 0.2, 1.0);
    w.step();
    w.remove_box(b);
    let s = scan_of(&mut w, r);
    assert!((s[6] - 2.5).abs() < TOL, "{}", s[6]);
    w.step();
    let s = scan_of(&mut w, r);
    assert!((s[6] - 2.5).abs() < TOL, "{}", s[6]);
    assert!(w.snapshot().boxes[0].delivered);
}
