//! Same seed → bit-identical trajectories; another seed differs (noise on); a clone
//! of a prepared world behaves exactly like the original.
mod common;
use forage_sim::noise::SimRng;
use forage_sim::{BoxId, PhysicsEngine, Pose, RobotId, World};
use rand::{RngExt, SeedableRng};

fn prepared(e: PhysicsEngine) -> World {
    let cfg = common::on(e);
    let mut w = World::new(&cfg);
    for i in 0..3 {
        w.add_robot(Pose::new(-0.2 + 0.2 * i as f64, 0.0, 1.0));
    }
    w.add_box(Pose::new(0.5, 1.0, 0.0), 0.2, 1.0);
    w
}

/// Run an episode with scripted random commands (from their own stream) and return
/// every pose and scan reading as bits.
fn trace(mut w: World, seed: u64) -> Vec<u64> {
    w.reseed(seed);
    let mut cmd = SimRng::seed_from_u64(5);
    let mut out = Vec::new();
    let mut scan = [0.0; 13];
    for s in 0..1200 {
        if s % 4 == 0 {
            for i in 0..3 {
                w.scan(RobotId(i), &mut scan);
                out.extend(scan.iter().map(|v| v.to_bits()));
                w.set_command(
                    RobotId(i),
                    cmd.random_range(0.0..0.3),
                    cmd.random_range(-1.0..1.0),
                );
            }
        }
        w.step();
        for i in 0..3 {
            let p = w.robot_pose(RobotId(i));
            out.extend([p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()]);
        }
        let b = w.box_pose(BoxId(0));
        out.extend([b.x.to_bits(), b.y.to_bits(), b.theta.to_bits()]);
    }
    out
}

fn same_seed_identical_other_seed_differs(e: PhysicsEngine) {
    let base = prepared(e);
    let a = trace(base.clone(), 42);
    let b = trace(base.clone(), 42);
    assert_eq!(a, b, "same seed must give bit-identical trajectories");
    let c = trace(base.clone(), 43);
    assert_ne!(a, c, "another seed must differ with noise on");
    // A freshly built world and a clone of a used one give the same episode.
    assert_eq!(trace(prepared(e), 42), a);
    let mut used = prepared(e);
    used.set_command(RobotId(0), 0.2, 0.0);
    for _ in 0..10 {
        used.step();
    }
    let again = trace(base, 42);
    assert_eq!(again, a);
    assert_ne!(
        trace(used, 42),
        a,
        "a world that has moved is a different start"
    );
}

/// Poses over an episode where each robot scans every `scan_every` steps (0: never).
fn motion(e: PhysicsEngine, scan_every: usize) -> Vec<u64> {
    let mut w = prepared(e);
    w.reseed(8);
    let mut out = Vec::new();
    let mut scan = [0.0; 13];
    for s in 0..600 {
        if scan_every > 0 && s % scan_every == 0 {
            for i in 0..3 {
                w.scan(RobotId(i), &mut scan);
            }
        }
        if s % 40 == 0 {
            for i in 0..3 {
                w.set_command(RobotId(i), 0.25, 0.4 * (i as f64 - 1.0));
            }
        }
        w.step();
        for i in 0..3 {
            let p = w.robot_pose(RobotId(i));
            out.extend([p.x.to_bits(), p.y.to_bits(), p.theta.to_bits()]);
        }
    }
    out
}

fn scanning_never_changes_motion(e: PhysicsEngine) {
    // LiDAR noise has its own stream, and a scan right after a reset refreshes the
    // collision state exactly as the next step would.
    let never = motion(e, 0);
    assert_eq!(motion(e, 1), never);
    assert_eq!(motion(e, 4), never);
}

/// The fast engine is bit-identical across threads: worlds stepped on two threads
/// at once give the trace of one stepped alone.
fn same_trace_on_other_threads(e: PhysicsEngine) {
    let alone = trace(prepared(e), 42);
    let traces: Vec<Vec<u64>> = std::thread::scope(|s| {
        let hs: Vec<_> = (0..2)
            .map(|_| s.spawn(move || trace(prepared(e), 42)))
            .collect();
        hs.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for t in traces {
        assert_eq!(t, alone);
    }
}

on_both_engines!(
    same_seed_identical_other_seed_differs,
    scanning_never_changes_motion,
    same_trace_on_other_threads,
);
