//! Occlusion-based slots: a robot pushes the box when the box hides the goal
//! from it, and otherwise goes round the box (Chen, Gauci, Li, Kolling & Groß,
//! "Occlusion-based cooperative transport with a swarm of miniature mobile
//! robots", IEEE T-RO 31(2), 2015). No formation and no communication: each
//! robot's slot follows from where it stands, the box and the goal, and the
//! robot's own controller (the fuzzy rules or go-to-point) drives it there.
//! Robots queue behind the pushers and push on them, so a load that one robot
//! cannot move is moved by as many as fit behind it (issue #33).
use serde::{Deserialize, Serialize};

use crate::sim::Pose;

/// `[swarm] slots`: where each robot's slot comes from.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SlotRule {
    /// The paper's: the U formation, moved by the policy (or the scripted driver).
    #[default]
    Formation,
    /// Each robot's own, by the occlusion rule ([`occlusion_slot`]); the
    /// policy's formation actions then move no robot.
    Occlusion,
}

impl SlotRule {
    /// The config / flag name.
    pub fn name(self) -> &'static str {
        match self {
            SlotRule::Formation => "formation",
            SlotRule::Occlusion => "occlusion",
        }
    }

    /// What the scripted baseline is called over these slots (the U's
    /// driver, or the occlusion rule alone: it then holds the U still).
    pub fn baseline_name(self) -> &'static str {
        match self {
            SlotRule::Formation => "scripted baseline",
            SlotRule::Occlusion => "occlusion rule",
        }
    }

    /// Whether this is the default (the paper's; left out of written configs).
    pub fn is_formation(&self) -> bool {
        *self == SlotRule::Formation
    }
}

/// How far past the box's centre a pusher aims (fraction of the half side):
/// its slot lies inside the box, so the robot presses on it as hard as its
/// traction allows, as the U's slots do when it pushes.
const PUSH_DEPTH: f64 = 1.0;
/// Clearance (m) between a circling robot and the box's corners: wide enough
/// that a robot going round, cutting in as it chases a slot that moves with
/// it, does not push the box off the goal line (3 robots, 3 kg, fast engine:
/// 0.1 m 62 %, 0.3 m 88 %, 0.5 m 72 %; docs/SCALE.md).
const ORBIT_CLEARANCE: f64 = 0.3;
/// The shadow is widened by this fraction of a robot's radius on each side:
/// a robot whose body half overlaps it pushes too, so two robots can push side
/// by side on a box about two robots wide, as a load that needs two pushers
/// wants (3 kg, 3 robots: 78 % without, 85 % with; docs/SCALE.md).
const SHADOW_WIDENING: f64 = 0.5;
/// How far round the box (rad) a circling robot's slot runs ahead of it.
const ORBIT_STEP: f64 = 0.6;

/// Whether the square box (`pose`, side `side`) hides the point `goal` from
/// `p`: the segment from `p` to the goal crosses the box (slab test in the
/// box's frame).
pub fn occluded(p: (f64, f64), goal: (f64, f64), pose: Pose, side: f64) -> bool {
    let (c, s) = (pose.theta.cos(), pose.theta.sin());
    let local = |x: f64, y: f64| {
        let (dx, dy) = (x - pose.x, y - pose.y);
        (c * dx + s * dy, -s * dx + c * dy)
    };
    let a = local(p.0, p.1);
    let b = local(goal.0, goal.1);
    let h = side / 2.0;
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (from, to) in [(a.0, b.0), (a.1, b.1)] {
        let d = to - from;
        if d.abs() < 1e-12 {
            if from.abs() > h {
                return false;
            }
            continue;
        }
        let (mut lo, mut hi) = ((-h - from) / d, (h - from) / d);
        if lo > hi {
            std::mem::swap(&mut lo, &mut hi);
        }
        t0 = t0.max(lo);
        t1 = t1.min(hi);
        if t0 > t1 {
            return false;
        }
    }
    true
}

/// The occlusion rule's slot for a robot at `p` (robot radius `r`), the box at
/// `pose` (side `side`) and the goal at `goal`, all in world coordinates:
/// - the goal hidden behind the box (widened by [`SHADOW_WIDENING`]): a point
///   past the box's centre toward the goal — the robot pushes;
/// - otherwise: a point [`ORBIT_STEP`] rad further round a circle that clears
///   the box's corners, the short way toward the side away from the goal —
///   the robot goes round until the box hides the goal.
pub fn occlusion_slot(
    p: (f64, f64),
    r: f64,
    pose: Pose,
    side: f64,
    goal: (f64, f64),
) -> (f64, f64) {
    let (gx, gy) = (goal.0 - pose.x, goal.1 - pose.y);
    let g = gx.hypot(gy);
    if g < 1e-9 {
        return (pose.x, pose.y);
    }
    let u = (gx / g, gy / g);
    if occluded(p, goal, pose, side + 2.0 * SHADOW_WIDENING * r) {
        let d = PUSH_DEPTH * side / 2.0;
        return (pose.x + d * u.0, pose.y + d * u.1);
    }
    let orbit = side * std::f64::consts::FRAC_1_SQRT_2 + r + ORBIT_CLEARANCE;
    let back = (-u.1).atan2(-u.0);
    let at = (p.1 - pose.y).atan2(p.0 - pose.x);
    let to_back = super::wrap_angle(back - at);
    let aim = at + to_back.clamp(-ORBIT_STEP, ORBIT_STEP);
    (pose.x + orbit * aim.cos(), pose.y + orbit * aim.sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOX: Pose = Pose {
        x: 1.0,
        y: 0.0,
        theta: 0.0,
    };

    #[test]
    fn the_box_hides_the_goal_only_from_behind_it() {
        let goal = (0.0, 0.0);
        assert!(occluded((2.0, 0.0), goal, BOX, 0.2));
        assert!(occluded((2.0, 0.09), goal, BOX, 0.2));
        assert!(!occluded((2.0, 0.3), goal, BOX, 0.2), "beside the shadow");
        assert!(
            !occluded((0.5, 0.0), goal, BOX, 0.2),
            "between box and goal"
        );
        assert!(!occluded((1.0, 1.0), goal, BOX, 0.2), "to the side");
        // A box turned 45° casts a wider shadow (its diagonal, 0.141 m half).
        let turned = Pose {
            theta: std::f64::consts::FRAC_PI_4,
            ..BOX
        };
        let far = (-1.0, 0.13);
        assert!(occluded((1.5, 0.13), far, turned, 0.2));
        assert!(!occluded((1.5, 0.13), far, BOX, 0.2));
    }

    #[test]
    fn a_robot_behind_pushes_toward_the_goal_and_one_in_front_goes_round() {
        let goal = (0.0, 0.0);
        let push = occlusion_slot((2.0, 0.0), 0.1, BOX, 0.2, goal);
        assert!(
            (push.0 - 0.9).abs() < 1e-12 && push.1.abs() < 1e-12,
            "{push:?}"
        );
        // In front of the box (between it and the goal), above the axis: it
        // goes round by the upper side, staying clear of the box's corners.
        let p = (0.5, 0.05);
        let s = occlusion_slot(p, 0.1, BOX, 0.2, goal);
        let orbit = 0.2 * std::f64::consts::FRAC_1_SQRT_2 + 0.1 + ORBIT_CLEARANCE;
        assert!(((s.0 - 1.0).hypot(s.1) - orbit).abs() < 1e-12);
        assert!(s.1 > p.1, "goes round the short way: {s:?}");
        let below = occlusion_slot((0.5, -0.05), 0.1, BOX, 0.2, goal);
        assert!(below.1 < -0.05, "{below:?}");
        // Beside the box, nearly behind: the slot is the back of the orbit.
        let s = occlusion_slot((1.3, 0.3), 0.1, BOX, 0.2, goal);
        assert!(s.0 > 1.0 && s.1 < 0.3, "{s:?}");
    }
}
