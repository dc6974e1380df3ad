//! The geometry the world and both engines share: a body's [`Pose`] and the
//! arena's walls as boxes. It lives apart from [`crate::world`] so that the
//! engines and the world import it, never each other.
use crate::config::ArenaConfig;

/// A pose in the world frame: position (m) and heading (rad, CCW from +x).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pose {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad), counter-clockwise from +x.
    pub theta: f64,
}

impl Pose {
    /// A pose from its parts.
    pub fn new(x: f64, y: f64, theta: f64) -> Pose {
        Pose { x, y, theta }
    }
}

/// The four walls as boxes (centre x, centre y, half-extent x, half-extent y), in
/// the order +y, −y, +x, −x: their inner faces are the arena edges; the corners
/// overlap.
pub(crate) fn wall_boxes(a: &ArenaConfig) -> [(f64, f64, f64, f64); 4] {
    let (hw, hh, t) = (a.width / 2.0, a.height / 2.0, a.wall_thickness);
    [
        (0.0, hh + t / 2.0, hw + t, t / 2.0),
        (0.0, -hh - t / 2.0, hw + t, t / 2.0),
        (hw + t / 2.0, 0.0, t / 2.0, hh + t),
        (-hw - t / 2.0, 0.0, t / 2.0, hh + t),
    ]
}
