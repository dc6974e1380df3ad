//! The one trait both physics engines implement: what [`crate::World`] asks of
//! the bodies, their contacts and the ray casts.
//!
//! The world keeps everything the engines share (commands, wheel forces, floor
//! friction, noise, random streams) and talks to an engine only through
//! [`Engine`]; the engines know nothing of the world. Robots and boxes are named
//! by their insertion index (robot `i`, box `k`), in the world's order.
use crate::config::PhysicsEngine;
use crate::geometry::Pose;

/// A body's velocity and heading: (vx, vy) (m/s), spin ω (rad/s), heading θ (rad).
pub(crate) type BodyState = (f64, f64, f64, f64);

/// A physics engine behind [`crate::World`]: rigid bodies for robots (discs) and
/// boxes (squares) inside four static walls, stepped with the explicit forces the
/// world sets, and LiDAR rays cast against them. `Send + Sync` so worlds run on
/// worker threads; [`Engine::clone_box`] is how a world clones its engine.
pub(crate) trait Engine: Send + Sync {
    /// Which engine this is (for the config and the random streams).
    fn kind(&self) -> PhysicsEngine;
    /// A copy of this engine's state (the episode reset clones a world).
    fn clone_box(&self) -> Box<dyn Engine>;
    /// Add a disc robot of `radius` (m) and `mass` (kg) at `pose`, at rest.
    fn add_robot(&mut self, pose: Pose, radius: f64, mass: f64);
    /// Add a square box of side `size` (m) and `mass` (kg) at `pose`, at rest.
    fn add_box(&mut self, pose: Pose, size: f64, mass: f64);
    /// Teleport robot `i`, with zero velocity.
    fn set_robot_pose(&mut self, i: usize, pose: Pose);
    /// Teleport box `k`, with zero velocity.
    fn set_box_pose(&mut self, k: usize, pose: Pose);
    /// Robot `i`'s velocity and heading, if it is simulated.
    fn robot_state(&self, i: usize) -> Option<BodyState>;
    /// Box `k`'s velocity and heading, if it is simulated.
    fn box_state(&self, k: usize) -> Option<BodyState>;
    /// The force (N, world frame) and torque (N·m) on robot `i` during the next step.
    fn set_robot_force(&mut self, i: usize, fx: f64, fy: f64, torque: f64);
    /// The force (N, world frame) and torque (N·m) on box `k` during the next step.
    fn set_box_force(&mut self, k: usize, fx: f64, fy: f64, torque: f64);
    /// Called before the world reads the states that set this step's forces; the
    /// rapier engine brings its collision state up to date here, so a step gives
    /// the same result whether or not a scan came first after a teleport.
    fn begin_step(&mut self) {}
    /// The `sin_cos` the wheel model should use with this engine (the library's
    /// on rapier, the fast engine's own cheaper one), so each engine's results
    /// stay what they were measured with.
    fn sin_cos(&self) -> fn(f64) -> (f64, f64);
    /// Advance one physics step under the forces set since the last.
    fn step(&mut self);
    /// Exact distances from robot `i`'s centre along each beam (`beams`: offsets
    /// from the heading, rad CCW) to the nearest other body or wall, capped at
    /// `range` (m); one value per beam into `out` (extra entries untouched).
    fn scan_exact(&mut self, i: usize, beams: &[f64], range: f64, out: &mut [f64]);
    /// Robot `i`'s pose.
    fn robot_pose(&self, i: usize) -> Pose;
    /// Box `k`'s pose.
    fn box_pose(&self, k: usize) -> Pose;
    /// Robot `i`'s world-frame velocity: (vx, vy) (m/s) and spin ω (rad/s).
    fn robot_velocity(&self, i: usize) -> (f64, f64, f64);
    /// Box `k`'s world-frame velocity: (vx, vy) (m/s) and spin ω (rad/s).
    fn box_velocity(&self, k: usize) -> (f64, f64, f64);
    /// Take box `k` out: no longer simulated, collided with or seen by rays.
    fn remove_box(&mut self, k: usize);
}

impl Clone for Box<dyn Engine> {
    fn clone(&self) -> Box<dyn Engine> {
        self.clone_box()
    }
}
