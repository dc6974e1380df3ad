//! The reward potential U of equation (8): a repulsive charge (−1) at the box
//! centre and an attractive one (+1) on the box side opposite the goal.
//!
//! U(x) = Σ qᵢ (x − xᵢ)/‖x − xᵢ‖ sums one unit vector per charge, so |U| ≤ 2; the
//! reward uses the normalised value (|U|/2)^β ∈ [0, 1]. |U| is large only between
//! the two charges, where the two unit vectors point opposite ways, i.e. right
//! behind the box as seen from the goal.

use serde::{Deserialize, Serialize};

/// Where equation (8)'s attractive (+1) charge sits (see `TaskConfig::attractor`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Attractor {
    /// On the box side opposite the goal (the paper's words, read literally).
    #[default]
    Behind,
    /// At the goal itself: the lens of high |U| then spans the box–goal segment,
    /// i.e. the straight approach from the nest, which is what the paper says U
    /// is for ("to prevent the swarm from heading straight towards the box").
    Goal,
}

/// The attractive charge's position for `which` (see [`attractor`] for `Behind`).
pub fn attractor_at(
    which: Attractor,
    box_xy: (f64, f64),
    goal: (f64, f64),
    offset: f64,
) -> (f64, f64) {
    match which {
        Attractor::Behind => attractor(box_xy, goal, offset),
        Attractor::Goal => goal,
    }
}

/// Where the attractive charge sits: on the far side of the box from the goal,
/// `offset` metres from the box centre (we use half the box side + one robot radius,
/// where a robot touching the box's far face would be).
pub fn attractor(box_xy: (f64, f64), goal: (f64, f64), offset: f64) -> (f64, f64) {
    let (dx, dy) = (box_xy.0 - goal.0, box_xy.1 - goal.1);
    let d = (dx * dx + dy * dy).sqrt();
    if d < 1e-12 {
        return box_xy;
    }
    (box_xy.0 + offset * dx / d, box_xy.1 + offset * dy / d)
}

/// The field U(x) of equation (8) (α = 1): −unit(x − box) + unit(x − attractor).
/// A point exactly on a charge contributes nothing for that charge.
pub fn field(x: (f64, f64), box_xy: (f64, f64), goal: (f64, f64), offset: f64) -> (f64, f64) {
    field_between(x, box_xy, attractor(box_xy, goal, offset))
}

/// The field U(x) for a repulsive charge at `box_xy` and the attractive one at `att`.
pub fn field_between(x: (f64, f64), box_xy: (f64, f64), att: (f64, f64)) -> (f64, f64) {
    let unit = |c: (f64, f64)| {
        let (dx, dy) = (x.0 - c.0, x.1 - c.1);
        let d = (dx * dx + dy * dy).sqrt();
        if d < 1e-12 {
            (0.0, 0.0)
        } else {
            (dx / d, dy / d)
        }
    };
    let r = unit(box_xy);
    let a = unit(att);
    (a.0 - r.0, a.1 - r.1)
}

/// (|U(x)|/2)^β, the normalised potential the reward thresholds against ε.
pub fn magnitude_beta(
    x: (f64, f64),
    box_xy: (f64, f64),
    goal: (f64, f64),
    offset: f64,
    beta: f64,
) -> f64 {
    magnitude_beta_between(x, box_xy, attractor(box_xy, goal, offset), beta)
}

/// (|U|/2)^β for a repulsive charge at `box_xy` and the attractive one at `att`.
pub fn magnitude_beta_between(
    x: (f64, f64),
    box_xy: (f64, f64),
    att: (f64, f64),
    beta: f64,
) -> f64 {
    let (ux, uy) = field_between(x, box_xy, att);
    ((ux * ux + uy * uy).sqrt() / 2.0)
        .clamp(0.0, 1.0)
        .powf(beta)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_values() {
        // Box at (1, 0), goal at the origin, offset 0.2: attractor at (1.2, 0).
        let b = (1.0, 0.0);
        let g = (0.0, 0.0);
        assert_eq!(attractor(b, g, 0.2), (1.2, 0.0));
        // Between the charges at (1.1, 0): −(+x̂) + (−x̂) = (−2, 0), |U|/2 = 1.
        let u = field((1.1, 0.0), b, g, 0.2);
        assert!((u.0 + 2.0).abs() < 1e-12 && u.1.abs() < 1e-12);
        assert!((magnitude_beta((1.1, 0.0), b, g, 0.2, 60.0) - 1.0).abs() < 1e-12);
        // On the goal side at (0.5, 0): both unit vectors are −x̂ and cancel.
        assert!(magnitude_beta((0.5, 0.0), b, g, 0.2, 1.0).abs() < 1e-12);
        // At (1.1, 0.1): unit vectors (0.1,0.1)/√0.02 and (−0.1,0.1)/√0.02;
        // −r + a = (−0.2, 0)/√0.02 = (−√2, 0), so |U|/2 = √2/2 and ^2 = 0.5.
        let m = magnitude_beta((1.1, 0.1), b, g, 0.2, 2.0);
        assert!((m - 0.5).abs() < 1e-12, "{m}");
    }

    #[test]
    fn goal_attractor_forbids_the_straight_approach_only() {
        // Box at (1, 0), goal at the origin: the lens spans the segment between them.
        let b = (1.0, 0.0);
        let g = (0.0, 0.0);
        let att = attractor_at(Attractor::Goal, b, g, 0.2);
        assert_eq!(att, g);
        let m = |p| magnitude_beta_between(p, b, att, 60.0);
        // On the segment (the straight path from the nest): |U|/2 = 1.
        assert!((m((0.5, 0.0)) - 1.0).abs() < 1e-12);
        assert!(m((0.6, 0.05)) > 0.2);
        // Behind the box, and well to the side: below ε, so approaching pays.
        assert!(m((1.5, 0.0)) < 1e-12);
        assert!(m((1.0, 0.6)) < 0.2);
        // Behind: the literal reading is unchanged.
        let behind = attractor_at(Attractor::Behind, b, g, 0.2);
        assert_eq!(behind, attractor(b, g, 0.2));
    }

    #[test]
    fn bounded_and_symmetric_about_the_box_goal_line() {
        let b = (0.7, -1.1);
        let g = (0.0, 0.0);
        let axis = (
            (b.0 - g.0) / 1.3038404810405297,
            (b.1 - g.1) / 1.3038404810405297,
        );
        for i in 0..50 {
            for j in 0..50 {
                let p = (-2.5 + 0.1 * i as f64, -2.5 + 0.1 * j as f64);
                let m = magnitude_beta(p, b, g, 0.2, 1.0);
                assert!((0.0..=1.0).contains(&m));
                // Mirror p about the line through g and b.
                let t = (p.0 - g.0) * axis.0 + (p.1 - g.1) * axis.1;
                let foot = (g.0 + t * axis.0, g.1 + t * axis.1);
                let q = (2.0 * foot.0 - p.0, 2.0 * foot.1 - p.1);
                let mq = magnitude_beta(q, b, g, 0.2, 1.0);
                assert!((m - mq).abs() < 1e-9, "{p:?} {m} vs {q:?} {mq}");
            }
        }
    }
}
