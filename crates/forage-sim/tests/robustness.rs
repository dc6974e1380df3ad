//! 10⁵ physics steps of random wheel commands for 10 robots and 3 boxes, noise on:
//! no NaN, nothing outside the arena, nothing through a wall.
mod common;
use forage_sim::noise::SimRng;
use forage_sim::{BoxId, Pose, RobotId, World, WorldConfig};
use rand::{RngExt, SeedableRng};

#[test]
fn random_driving_stays_finite_and_inside() {
    let cfg = WorldConfig::default();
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
        }
    }
    // The run must actually have pressed robots against walls.
    assert!(
        contacts_with_walls > 1000,
        "robots touched walls only {contacts_with_walls} times"
    );
}
