//! A plain copy of what a world looks like at one instant, for pictures and logs.
use serde::{Deserialize, Serialize};

/// One robot as drawn: centre, heading and radius (m, rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotShot {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub radius: f64,
}

/// One square box as drawn: centre, rotation and side length (m, rad).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BoxShot {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
    pub size: f64,
    /// Already delivered (drawn faded, no longer in the physics).
    pub delivered: bool,
}

/// The world at one instant. The arena spans [-width/2, width/2] × [-height/2, height/2].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Snapshot {
    pub time: f64,
    pub arena_width: f64,
    pub arena_height: f64,
    pub robots: Vec<RobotShot>,
    pub boxes: Vec<BoxShot>,
}
