//! One test per observation term (a new term adds its own here), then the
//! table's derived facts.
use std::f64::consts::PI;

use super::*;
use crate::config::Config;
use crate::driver::{Driver, ScriptedDriver};
use crate::observation::{index_of, LEGACY_TERMS};

/// The paper's scene a few macro steps into an episode of the baseline, with
/// `edit` applied to the config first.
fn env_after(steps: usize, edit: impl Fn(&mut Config)) -> Foraging {
    let mut c = Config::default();
    edit(&mut c);
    let mut e = Foraging::new(&c.world, &c.swarm, &c.task).unwrap();
    e.reset_episode(11);
    let mut d = ScriptedDriver::new();
    let (mut obs, mut act) = ([0.0; OBS_DIM], [0.0; 3]);
    for _ in 0..steps {
        e.observe(&mut obs);
        d.act(&e, &obs, &mut act);
        e.step_action(&act);
    }
    e
}

/// The value of term `name` in `e`.
fn term(e: &Foraging, name: &str) -> f64 {
    let mut obs = [0.0; OBS_DIM];
    e.observe(&mut obs);
    obs[TERMS.iter().position(|t| t.name == name).unwrap()]
}

/// The box the scene is about, and the formation's pose.
fn scene(e: &Foraging) -> ((f64, f64), Pose) {
    let b = e.world.box_pose(e.current_box().unwrap());
    ((b.x, b.y), e.swarm.formation.pose)
}

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-12, "{a} != {b}");
}

use crate::sim::Pose;

#[test]
fn box_dist_is_the_formation_to_box_distance_over_the_arena_side() {
    let e = env_after(5, |_| {});
    let ((bx, by), f) = scene(&e);
    close(term(&e, "box_dist"), (bx - f.x).hypot(by - f.y) / 5.0);
}

#[test]
fn box_angle_is_the_box_bearing_from_the_heading_over_pi() {
    let e = env_after(5, |_| {});
    let ((bx, by), f) = scene(&e);
    let a = (by - f.y).atan2(bx - f.x) - f.theta;
    close(term(&e, "box_angle"), a.sin().atan2(a.cos()) / PI);
}

#[test]
fn goal_dist_is_the_box_to_nest_distance_over_the_arena_side() {
    // Off-centre nest, wider arena: the larger side divides.
    let e = env_after(3, |c| {
        c.world.arena.width = 6.0;
        c.task.nest.x = 1.0;
        c.task.nest.y = -0.5;
    });
    let ((bx, by), _) = scene(&e);
    close(term(&e, "goal_dist"), (bx - 1.0).hypot(by + 0.5) / 6.0);
}

#[test]
fn goal_angle_is_the_box_to_nest_direction_from_the_heading_over_pi() {
    let e = env_after(3, |c| c.task.nest.y = 1.0);
    let ((bx, by), f) = scene(&e);
    let a = (1.0 - by).atan2(-bx) - f.theta;
    close(term(&e, "goal_angle"), a.sin().atan2(a.cos()) / PI);
}

#[test]
fn rotation_is_the_last_rate_or_the_heading_per_the_config() {
    let mut e = env_after(0, |_| {});
    e.step_action(&[0.0, -0.25, 0.0]);
    assert_eq!(term(&e, "rotation"), -0.25);
    e.step_action(&[0.0, 7.0, 0.0]);
    assert_eq!(term(&e, "rotation"), 1.0, "clipped like the action");
    let e = env_after(4, |c| c.task.rotation_obs = RotationObs::Heading);
    close(term(&e, "rotation"), e.swarm.formation.pose.theta / PI);
}

#[test]
fn scale_maps_the_radius_limits_to_minus_one_and_one() {
    let mut e = env_after(0, |_| {});
    let f = e.swarm_cfg.formation.clone();
    for (r, want) in [(f.radius_min, -1.0), (f.radius_max, 1.0)] {
        e.swarm.formation.radius = r;
        close(term(&e, "scale"), want);
    }
}

#[test]
fn every_term_stays_within_its_bounds() {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for steps in [0, 10, 40] {
        let e = env_after(steps, |_| {});
        let (l, h) = e.observation_bounds();
        let mut obs = [0.0; OBS_DIM];
        e.observe(&mut obs);
        for k in 0..OBS_DIM {
            assert!(
                l[k] <= obs[k] && obs[k] <= h[k],
                "{}: {}",
                TERMS[k].name,
                obs[k]
            );
        }
        lo = lo.min(l[0]);
        hi = hi.max(h[0]);
    }
    assert_eq!((lo, hi), (0.0, 2f64.sqrt()));
}

#[test]
fn the_table_is_what_the_shipped_policies_and_the_trace_expect() {
    // The shipped policies carry no record: they were trained on the first six
    // (a term appended after them makes a new observation, which those
    // policies are then refused for, by name).
    assert_eq!(crate::observation::names(TERMS)[..6], LEGACY_TERMS);
    // The scripted driver finds its terms by name.
    assert_eq!(index_of(TERMS, "goal_angle"), 3);
    // Trace columns come out as they always were (docs/TRACE.md, tests/golden).
    let cols = crate::episode::trace_fixed_columns();
    assert_eq!(
        cols[15..21],
        [
            "obs_box_dist",
            "obs_box_angle",
            "obs_goal_dist",
            "obs_goal_angle",
            "obs_rotation",
            "obs_scale"
        ]
    );
    assert_eq!(cols.len(), 20 + OBS_DIM);
    assert_eq!(
        observation_record(),
        serde_json::json!(crate::observation::names(TERMS))
    );
    let md = observation_markdown();
    for t in TERMS {
        assert!(md.contains(&format!("`obs_{}`", t.name)), "{md}");
    }
    assert!(md.contains("[0, 1.4142]"), "{md}");
}
