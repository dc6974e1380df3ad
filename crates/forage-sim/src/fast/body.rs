//! The fast engine's bodies: discs (robots) and oriented squares (boxes) with
//! their state, this step's forces and the solver's scratch, and the four static
//! walls as half-planes.
use crate::geometry::Pose;

use super::trig::sin_cos;

#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Shape {
    /// Radius (m).
    Disc(f64),
    /// Half side (m).
    Square(f64),
}

/// One rigid body, its forces for this step and the solver's scratch.
#[derive(Clone, Copy, Debug)]
pub(super) struct Body {
    pub(super) x: f64,
    pub(super) y: f64,
    /// Heading (rad), kept in (−π, π].
    pub(super) th: f64,
    /// cos θ, sin θ at the start of the step; kept for squares only (discs need
    /// no orientation in contacts, and a scan computes its own).
    pub(super) c: f64,
    pub(super) s: f64,
    pub(super) vx: f64,
    pub(super) vy: f64,
    pub(super) w: f64,
    pub(super) inv_m: f64,
    pub(super) inv_i: f64,
    pub(super) shape: Shape,
    /// Radius of the bounding circle (m).
    pub(super) bound: f64,
    pub(super) enabled: bool,
    /// In at least one contact this step (solved by substeps; else integrated in
    /// closed form).
    pub(super) touched: bool,
    pub(super) fx: f64,
    pub(super) fy: f64,
    pub(super) torque: f64,
    /// Pose at the start of the step, and the rotation since (cos, sin), for the
    /// separations inside the substeps.
    pub(super) x0: f64,
    pub(super) y0: f64,
    pub(super) th0: f64,
    pub(super) qc: f64,
    pub(super) qs: f64,
}

impl Body {
    /// A body at rest at `pose` (heading wrapped into (−π, π]) with `mass` (kg),
    /// moment of `inertia` (kg·m²) and bounding radius `bound` (m).
    pub(super) fn new(pose: Pose, shape: Shape, mass: f64, inertia: f64, bound: f64) -> Body {
        let th = wrap(pose.theta);
        let (s, c) = sin_cos(th);
        Body {
            x: pose.x,
            y: pose.y,
            th,
            c,
            s,
            vx: 0.0,
            vy: 0.0,
            w: 0.0,
            inv_m: 1.0 / mass,
            inv_i: 1.0 / inertia,
            shape,
            bound,
            enabled: true,
            touched: false,
            fx: 0.0,
            fy: 0.0,
            torque: 0.0,
            x0: pose.x,
            y0: pose.y,
            th0: th,
            qc: 1.0,
            qs: 0.0,
        }
    }
}

/// The four walls as half-planes: inward faces at x = ±hw, y = ±hh. Bodies never
/// get near the walls' outer sides, so the half-planes are the same surfaces as
/// rapier's wall boxes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Walls {
    /// Half the arena's width (m).
    pub(super) hw: f64,
    /// Half the arena's height (m).
    pub(super) hh: f64,
}

/// An angle in (−π, π], like rapier's `Rotation::angle`.
pub(super) fn wrap(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if a > PI || a <= -PI {
        let w = a - TAU * (a / TAU).round();
        if w <= -PI {
            w + TAU
        } else {
            w
        }
    } else {
        a
    }
}
