//! 10⁵ physics steps of random wheel commands for 10 robots and 3 boxes, noise on,
//! on each engine: no NaN, nothing outside the arena, nothing through a wall or
//! into another body.
mod common;
use forage_sim::noise::SimRng;
use forage_sim::{BoxId, PhysicsEngine, Pose, RobotId, World};
use rand::{RngExt, SeedableRng};

/// How deep point (x, y) lies inside the square of centre `c`, side `size` (m;
/// ≤ 0 outside).
fn depth_in_square(x: f64, y: f64, c: Pose, size: f64) -> f64 {
    let (s, co) = c.theta.sin_cos();
    let (dx, dy) = (x - c.x, y - c.y);
    let (lx, ly) = (co * dx + s * dy, -s * dx + co * dy);
    let h = size / 2.0;
    (h - lx.abs()).min(h - ly.abs())
}

/// The largest overlap between any two bodies (m): robots as discs, boxes as
/// squares (a square's corners tested against the other square, both ways).
fn worst_overlap(w: &World) -> f64 {
    let rr = w.config().robot.radius;
    let robots: Vec<Pose> = (0..w.n_robots())
        .map(|i| w.robot_pose(RobotId(i)))
        .collect();
    let boxes: Vec<(Pose, f64)> = (0..w.n_boxes())
        .map(|k| (w.box_pose(BoxId(k)), w.box_size(BoxId(k))))
        .collect();
    let mut worst = 0.0f64;
    for (i, a) in robots.iter().enumerate() {
        for b in &robots[i + 1..] {
            worst = worst.max(2.0 * rr - (a.x - b.x).hypot(a.y - b.y));
        }
        for &(c, size) in &boxes {
            // Distance from the robot's centre to the square, negative inside.
            let (s, co) = c.theta.sin_cos();
            let (dx, dy) = (a.x - c.x, a.y - c.y);
            let (lx, ly) = (co * dx + s * dy, -s * dx + co * dy);
            let h = size / 2.0;
            let (ex, ey) = ((lx.abs() - h).max(0.0), (ly.abs() - h).max(0.0));
            let out = ex.hypot(ey);
            let dist = if out > 0.0 {
                out
            } else {
                -depth_in_square(a.x, a.y, c, size)
            };
            worst = worst.max(rr - dist);
        }
    }
    for (k, &(a, sa)) in boxes.iter().enumerate() {
        for &(b, sb) in &boxes[k + 1..] {
            for (p, q, sp, sq) in [(a, b, sa, sb), (b, a, sb, sa)] {
                let (s, c) = p.theta.sin_cos();
                let h = sp / 2.0;
                for (lx, ly) in [(h, h), (-h, h), (-h, -h), (h, -h)] {
                    let (x, y) = (p.x + c * lx - s * ly, p.y + s * lx + c * ly);
                    worst = worst.max(depth_in_square(x, y, q, sq));
                }
            }
        }
    }
    worst
}

fn random_driving_stays_finite_and_inside(e: PhysicsEngine) {
    let cfg = common::on(e);
    let (hw, hh) = (cfg.arena.width / 2.0, cfg.arena.height / 2.0);
    let rr = cfg.robot.radius;
    let mut w = World::new(&cfg);
    let mut rng = SimRng::seed_from_u64(2024);
    for i in 0..10 {
        // Two rows of five, 0.5 m apart.
        let (x, y) = (-1.0 + 0.5 * (i % 5) as f64, -1.5 + 3.0 * (i / 5) as f64);
        w.add_robot(Pose::new(x, y, rng.random_range(-3.0..3.0)));
    }
    for k in 0..3 {
        w.add_box(
            Pose::new(-1.0 + 1.0 * k as f64, 0.0, 0.3 * k as f64),
            0.2 + 0.1 * k as f64,
            1.0,
        );
    }
    w.reseed(99);
    let vmax = cfg.robot.max_wheel_speed;
    let steps = 100_000;
    let mut scan = [0.0; 13];
    // Bodies may overlap walls by the solver's slop; 1 cm is far above it and far
    // below a tunnelled body (which would be ≥ a radius outside).
    let tol = 0.01;
    let mut contacts_with_walls = 0usize;
    let mut deepest = 0.0f64;
    for s in 0..steps {
        if s % 30 == 0 {
            for i in 0..10 {
                // Full-speed commands, often into walls and each other.
                let vl = rng.random_range(-vmax..vmax);
                let vr = if rng.random_bool(0.3) {
                    vl
                } else {
                    rng.random_range(-vmax..vmax)
                };
                w.set_wheel_speeds(RobotId(i), vl, vr);
            }
        }
        w.step();
        if s % 4 == 0 {
            w.scan(RobotId(s % 10), &mut scan);
            assert!(
                scan.iter()
                    .all(|d| d.is_finite() && (0.0..=4.0).contains(d)),
                "step {s}: {scan:?}"
            );
        }
        for i in 0..10 {
            let p = w.robot_pose(RobotId(i));
            assert!(
                p.x.is_finite() && p.y.is_finite() && p.theta.is_finite(),
                "step {s} robot {i}: {p:?}"
            );
            assert!(
                p.x.abs() <= hw - rr + tol && p.y.abs() <= hh - rr + tol,
                "step {s} robot {i} outside: {p:?}"
            );
            if p.x.abs() > hw - rr - 1e-3 || p.y.abs() > hh - rr - 1e-3 {
                contacts_with_walls += 1;
            }
        }
        for k in 0..3 {
            let p = w.box_pose(BoxId(k));
            let half = w.box_size(BoxId(k)) / 2.0;
            assert!(
                p.x.is_finite() && p.y.is_finite() && p.theta.is_finite(),
                "step {s} box {k}: {p:?}"
            );
            // The centre of a square is at least half its side from any wall.
            assert!(
                p.x.abs() <= hw - half + tol && p.y.abs() <= hh - half + tol,
                "step {s} box {k} outside: {p:?}"
            );
            // And so is each of its corners (none through a wall).
            let (sn, cs) = p.theta.sin_cos();
            for (lx, ly) in [(half, half), (-half, half), (-half, -half), (half, -half)] {
                let (x, y) = (p.x + cs * lx - sn * ly, p.y + sn * lx + cs * ly);
                assert!(
                    x.abs() <= hw + tol && y.abs() <= hh + tol,
                    "step {s} box {k} corner outside: ({x}, {y})"
                );
            }
        }
        if s % 10 == 0 {
            let d = worst_overlap(&w);
            deepest = deepest.max(d);
            assert!(d < tol, "step {s}: two bodies overlap by {d} m");
        }
    }
    eprintln!("{e:?}: deepest overlap between bodies {deepest:.2e} m");
    // The run must actually have pressed robots against walls.
    assert!(
        contacts_with_walls > 1000,
        "robots touched walls only {contacts_with_walls} times"
    );
}

on_both_engines!(random_driving_stays_finite_and_inside);
