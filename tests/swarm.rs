//! The microscopic controllers and the formation on the real simulator.
#[path = "common/fll.rs"]
mod fll;
use forage::config::Config;
use forage::sim::RobotId;
use forage::sim::{Pose, World};
use forage::swarm::{range_bearing, Controller, Formation, Swarm, Unstick};
use rand::{RngExt, SeedableRng};

fn quiet_world() -> (Config, World) {
    let mut c = Config::default();
    c.world.noise.lidar.enabled = false;
    c.world.noise.actuator.enabled = false;
    let w = World::new(&c.world);
    (c, w)
}

#[test]
fn one_robot_reaches_random_targets_without_touching_walls() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for trial in 0..8 {
        let (c, mut w) = quiet_world();
        let half = c.world.arena.width / 2.0 - 0.5;
        let start = Pose::new(
            rng.random_range(-half..half),
            rng.random_range(-half..half),
            rng.random_range(-3.0..3.0),
        );
        let target = (rng.random_range(-half..half), rng.random_range(-half..half));
        let r = w.add_robot(start);
        let f = Formation::new(Pose::new(target.0, target.1, 0.0), 0.0001, 1.0, 1);
        let mut s = Swarm::new(
            vec![r],
            f,
            Controller::paper(),
            15.0,
            w.dt(),
            &w.config().lidar,
        );
        let mut reached = None;
        let limit = (60.0 / w.dt()) as usize;
        let wall = c.world.arena.width / 2.0 - c.world.robot.radius;
        for k in 0..limit {
            s.run(&mut w, 1, [0.0; 3], &c.swarm.formation, (2.5, 2.5), &[]);
            let p = w.robot_pose(r);
            assert!(
                p.x.abs() < wall - 0.005 && p.y.abs() < wall - 0.005,
                "trial {trial}: robot touched a wall at {p:?}"
            );
            let slot = s.formation.target_of(0);
            if range_bearing(p, slot).0 < 0.1 {
                reached = Some(k as f64 * w.dt());
                break;
            }
        }
        assert!(
            reached.is_some(),
            "trial {trial}: {start:?} → {target:?} not reached in 60 s"
        );
    }
}

/// vrot commanded by the paper controller with an obstacle at `bearing` (rad, CCW)
/// 0.3 m ahead and a far target straight ahead.
fn vrot_with_obstacle(bearing: f64) -> f64 {
    let (_, mut w) = quiet_world();
    let r = w.add_robot(Pose::new(-1.5, 0.0, 0.0));
    let d = 0.3 + 0.1 + 0.1; // centre distance: gap 0.3 m to a 0.2 m box
    w.add_box(
        Pose::new(-1.5 + d * bearing.cos(), d * bearing.sin(), 0.0),
        0.2,
        1.0,
    );
    let f = Formation::new(Pose::new(2.0, 0.0, 0.0), 0.0001, 1.0, 1);
    let mut s = Swarm::new(
        vec![r],
        f,
        Controller::paper(),
        15.0,
        w.dt(),
        &w.config().lidar,
    );
    s.control(&mut w, &[]);
    let (vl, vr) = w.wheel_speeds(r);
    vr - vl
}

#[test]
fn avoidance_turns_away_on_the_correct_side() {
    // Obstacle on the front-left → turn right (clockwise, vr < vl), and mirrored.
    let left = vrot_with_obstacle(0.9);
    let right = vrot_with_obstacle(-0.9);
    assert!(left < 0.0, "obstacle on the left: wheel difference {left}");
    assert!(
        right > 0.0,
        "obstacle on the right: wheel difference {right}"
    );
}

#[test]
fn three_robots_settle_into_the_u() {
    let (c, mut w) = quiet_world();
    let pose = Pose::new(0.3, -0.2, 0.7);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let robots: Vec<_> = (0..3)
        .map(|i| {
            w.add_robot(Pose::new(
                -1.2 + 0.5 * i as f64,
                1.2 + rng.random_range(-0.2..0.2),
                rng.random_range(-3.0..3.0),
            ))
        })
        .collect();
    let f = Formation::new(pose, 0.4, c.swarm.formation.alpha, 3);
    let mut s = Swarm::new(
        robots.clone(),
        f,
        Controller::paper(),
        15.0,
        w.dt(),
        &w.config().lidar,
    );
    // The formation holds still (rates 0) but reassigns slots like the task does.
    for _ in 0..60 {
        let pos = s.positions(&w);
        s.formation.reassign(&pos);
        s.run(&mut w, 60, [0.0; 3], &c.swarm.formation, (2.5, 2.5), &[]);
    }
    for (i, &r) in robots.iter().enumerate() {
        let (d, _) = range_bearing(w.robot_pose(r), s.formation.target_of(i));
        assert!(d < 0.12, "robot {i} is {d:.3} m from its slot");
    }
}

/// A pose as (x, y, θ).
type Xyt = (f64, f64, f64);

/// Two robots of an 8-robot run (scripted baseline, seed 7, episode 3) jammed
/// head-on at the left wall, each chasing a slot past the other: `(pose,
/// slot)` as the trace has them at macro step 300.
const JAM: [(Xyt, (f64, f64)); 2] = [
    ((-2.40, -1.45, -1.96), (-1.92, -1.23)),
    ((-2.32, -1.64, 1.96), (-2.24, -1.34)),
];

/// Seconds until both jammed robots are within 0.1 m of their slots (None:
/// not within `limit` s), with or without backing out of jams.
fn unjam_time(unstick: Unstick, limit: f64) -> Option<f64> {
    let (_, mut w) = quiet_world();
    let mut swarms: Vec<(RobotId, Swarm)> = JAM
        .iter()
        .map(|&((x, y, th), slot)| {
            let r = w.add_robot(Pose::new(x, y, th));
            let f = Formation::new(Pose::new(slot.0, slot.1, 0.0), 0.0001, 1.0, 1);
            let s = Swarm::new(
                vec![r],
                f,
                Controller::paper(),
                15.0,
                w.dt(),
                &w.config().lidar,
            )
            .with_unstick(unstick);
            (r, s)
        })
        .collect();
    let every = swarms[0].1.control_every();
    for k in 0..(limit / w.dt()) as usize {
        if k % every == 0 {
            for (_, s) in swarms.iter_mut() {
                s.control(&mut w, &[]);
            }
        }
        w.step();
        let home = swarms
            .iter()
            .all(|(r, s)| range_bearing(w.robot_pose(*r), s.formation.target_of(0)).0 < 0.1);
        if home {
            return Some(k as f64 * w.dt());
        }
    }
    None
}

#[test]
fn robots_jammed_head_on_back_out_and_reach_their_slots() {
    // The paper's rules never reverse: the jam lasts.
    assert_eq!(unjam_time(Unstick::OFF, 60.0), None);
    let t = unjam_time(Unstick::default(), 60.0);
    assert!(t.is_some(), "still jammed after 60 s with [swarm.unstick]");
}

/// Every rule base shipped in `rules/` reads as a robot controller, keeps the
/// paper's rules (only numbers differ), and commands a robot toward a target
/// dead ahead with nothing near (no shipped variant stands still or reverses).
#[test]
fn every_shipped_rule_base_is_a_controller_with_the_papers_rules() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/rules");
    // The structure: variables, terms and rules (names and descriptions
    // may say what the variant is).
    let words = |s: &str| {
        fll::without_numbers(s, |l| {
            ["InputVariable:", "OutputVariable:", "term:", "rule:"]
                .iter()
                .any(|k| l.starts_with(k))
        })
    };
    let paper = std::fs::read_to_string(format!("{dir}/paper.fll")).unwrap();
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "fll") {
            continue;
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let name = p.display().to_string();
        let mut c = Controller::from_fll(&text, &name).unwrap();
        assert_eq!(
            words(&text),
            words(&paper),
            "{name}: rules differ from paper.fll's"
        );
        let far = forage::swarm::Zones {
            left: 4.0,
            front: 4.0,
            right: 4.0,
        };
        let (vt, _) = c.command(far, 1.0, 0.0);
        assert!(
            vt > 0.0,
            "{name}: does not drive to a clear target ahead ({vt})"
        );
        n += 1;
    }
    assert!(n >= 5, "only {n} rule bases found in {dir}");
}
