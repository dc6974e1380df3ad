//! LiDAR against analytic distances (noise off), beam sides, range limit.
mod common;
use forage_sim::noise::SimRng;
use forage_sim::{PhysicsEngine, Pose, World, PAPER_LIDAR_ANGLES_DEG};
use rand::{RngExt, SeedableRng};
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

fn walls_match_analytic_distances(e: PhysicsEngine) {
    let cfg = common::quiet_on(e);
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

fn box_distance_axis_aligned_and_rotated(e: PhysicsEngine) {
    let cfg = common::quiet_on(e);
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

fn other_robot_distance_and_never_self(e: PhysicsEngine) {
    let cfg = common::quiet_on(e);
    let mut w = World::new(&cfg);
    let r = w.add_robot(Pose::new(0.0, 0.0, 0.0));
    let _other = w.add_robot(Pose::new(0.0, 1.0, 0.0));
    let s = scan_of(&mut w, r);
    // Beam 1 is paper −90° = +90° CCW: straight up, to the other robot's surface.
    assert!((s[1] - 0.9).abs() < TOL, "{}", s[1]);
    // Nothing reads its own body (0 or the radius).
    assert!(s.iter().all(|&d| d > 0.5), "{s:?}");
}

fn beam0_left_beam12_right(e: PhysicsEngine) {
    let cfg = common::quiet_on(e);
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

fn beyond_range_reads_max(e: PhysicsEngine) {
    let mut cfg = common::quiet_on(e);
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

fn removed_box_is_not_seen(e: PhysicsEngine) {
    let cfg = common::quiet_on(e);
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

on_both_engines!(
    walls_match_analytic_distances,
    box_distance_axis_aligned_and_rotated,
    other_robot_distance_and_never_self,
    beam0_left_beam12_right,
    beyond_range_reads_max,
    removed_box_is_not_seen
);

/// Noise-free scans of every robot agree between the engines on random scenes:
/// robots and boxes anywhere (touching, overlapping, against walls), boxes at any
/// rotation, one of them delivered.
#[test]
fn engines_agree_on_random_scenes() {
    let mut rng = SimRng::seed_from_u64(16);
    let mut worst = 0.0f64;
    let mut compared = 0;
    for scene in 0..300 {
        let n_robots = rng.random_range(1..=10usize);
        let n_boxes = rng.random_range(0..=3usize);
        let robots: Vec<Pose> = (0..n_robots)
            .map(|_| {
                Pose::new(
                    rng.random_range(-2.4..2.4),
                    rng.random_range(-2.4..2.4),
                    rng.random_range(-3.2..3.2),
                )
            })
            .collect();
        let boxes: Vec<(Pose, f64)> = (0..n_boxes)
            .map(|_| {
                (
                    Pose::new(
                        rng.random_range(-2.2..2.2),
                        rng.random_range(-2.2..2.2),
                        rng.random_range(-3.2..3.2),
                    ),
                    rng.random_range(0.1..0.4),
                )
            })
            .collect();
        let remove = n_boxes > 0 && rng.random_bool(0.3);
        let scans: Vec<Vec<[f64; 13]>> = [PhysicsEngine::Rapier, PhysicsEngine::Fast]
            .into_iter()
            .map(|e| {
                let mut w = World::new(&common::quiet_on(e));
                for p in &robots {
                    w.add_robot(*p);
                }
                for (p, size) in &boxes {
                    w.add_box(*p, *size, 1.0);
                }
                if remove {
                    w.remove_box(forage_sim::BoxId(0));
                }
                (0..n_robots)
                    .map(|i| {
                        let mut s = [f64::NAN; 13];
                        w.scan_exact(forage_sim::RobotId(i), &mut s);
                        s
                    })
                    .collect()
            })
            .collect();
        for (i, (a, b)) in scans[0].iter().zip(&scans[1]).enumerate() {
            for k in 0..13 {
                let d = (a[k] - b[k]).abs();
                worst = worst.max(d);
                compared += 1;
                assert!(
                    d < TOL,
                    "scene {scene} robot {i} beam {k}: rapier {} fast {} ({robots:?}, {boxes:?})",
                    a[k],
                    b[k]
                );
            }
        }
    }
    eprintln!("{compared} beams, largest difference {worst:.2e} m");
}
