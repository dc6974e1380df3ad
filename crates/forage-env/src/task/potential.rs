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
mod tests;
