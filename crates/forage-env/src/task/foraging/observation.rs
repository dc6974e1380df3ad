//! The foraging scenario's observation (paper §2.3): the term table. A new term
//! is one entry here (append it: the policy files record the order) plus its
//! test in `observation/tests.rs`; its size, bounds, trace column, Python space
//! and policy record follow.
use std::f64::consts::PI;

use super::{Foraging, RotationObs};
use crate::observation::{self, ObsTerm};
use crate::swarm::{range_bearing, wrap_angle};

/// The observation terms, in the order the policy sees them.
pub const TERMS: &[ObsTerm<Foraging>] = &[
    ObsTerm {
        name: "box_dist",
        unit: "arena side",
        doc: "distance from the formation centre to the current box",
        how: "‖box − formation‖ / max(arena width, height)",
        bounds: distance_bounds,
        compute: |e| range_bearing(e.swarm.formation.pose, e.target_xy()).0 / e.arena_scale(),
    },
    ObsTerm {
        name: "box_angle",
        unit: "π rad",
        doc: "bearing of the current box from the formation heading (CCW positive)",
        how: "wrap(atan2(box − formation) − heading) / π",
        bounds: unit_bounds,
        compute: |e| range_bearing(e.swarm.formation.pose, e.target_xy()).1 / PI,
    },
    ObsTerm {
        name: "goal_dist",
        unit: "arena side",
        doc: "distance from the current box to the nest centre",
        how: "‖nest − box‖ / max(arena width, height)",
        bounds: distance_bounds,
        compute: |e| {
            let (goal, b) = (e.goal(), e.target_xy());
            (goal.0 - b.0).hypot(goal.1 - b.1) / e.arena_scale()
        },
    },
    ObsTerm {
        name: "goal_angle",
        unit: "π rad",
        doc: "direction box → nest relative to the formation heading",
        how: "wrap(atan2(nest − box) − heading) / π",
        bounds: unit_bounds,
        compute: |e| {
            let (goal, b) = (e.goal(), e.target_xy());
            let theta = e.swarm.formation.pose.theta;
            wrap_angle((goal.1 - b.1).atan2(goal.0 - b.0) - theta) / PI
        },
    },
    ObsTerm {
        name: "rotation",
        unit: "1 (rate) or π rad (heading)",
        doc: "the formation's rotation, per `task.rotation_obs`",
        how: "rate: last v_rot action in [−1, 1]; heading: world-frame heading / π",
        bounds: unit_bounds,
        compute: |e| match e.task.rotation_obs {
            RotationObs::Rate => e.last_rates[1],
            RotationObs::Heading => e.swarm.formation.pose.theta / PI,
        },
    },
    ObsTerm {
        name: "scale",
        unit: "1",
        doc: "the formation radius within its limits",
        how: "2 (C − radius_min) / (radius_max − radius_min) − 1",
        bounds: unit_bounds,
        compute: |e| {
            let f = &e.swarm_cfg.formation;
            let span = (f.radius_max - f.radius_min).max(1e-9);
            2.0 * (e.swarm.formation.radius - f.radius_min) / span - 1.0
        },
    },
];

/// Observation size.
pub const OBS_DIM: usize = TERMS.len();

/// A distance term lies in [0, arena diagonal / larger side]: the formation
/// centre and the boxes stay inside the arena.
fn distance_bounds(e: &Foraging) -> (f64, f64) {
    let a = &e.world.config().arena;
    (0.0, a.width.hypot(a.height) / a.width.max(a.height))
}

/// Angles / π, the rotation and the scale lie in [−1, 1].
fn unit_bounds(_: &Foraging) -> (f64, f64) {
    (-1.0, 1.0)
}

/// The term table as markdown, for the paper's setting (docs/TRACE.md,
/// DESIGN-DECISIONS.md).
pub fn observation_markdown() -> String {
    let env = Foraging::new(
        &Default::default(),
        &Default::default(),
        &Default::default(),
    )
    .expect("the default scenario builds");
    observation::markdown(TERMS, &env)
}

/// What a policy file trained on this scenario records in `metadata.observation`
/// (training writes it: `"observation": forage_env::task::foraging::observation_record()`).
pub fn observation_record() -> serde_json::Value {
    observation::record(TERMS)
}

#[cfg(test)]
mod tests;
