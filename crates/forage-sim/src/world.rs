//! The world: walls, robots and boxes, stepped with explicit floor friction and
//! wheel forces, plus LiDAR ray casts, on one of two engines.
//!
//! This module holds everything the engines share: the robots' commands, wheel
//! biases and drive integrals, the boxes' sizes and delivery state, the random
//! streams, the wheel forces (`drive`), the floor friction and the LiDAR noise. The
//! engine (rapier or [`crate::fast`], chosen by `world.physics.engine`) holds the
//! bodies, solves the contacts and casts the rays; the world reaches it through
//! the one `engine::Engine` trait, and [`Pose`] and the walls come from
//! [`crate::geometry`], so neither engine imports this module. The public API is f64 and SI. Top-down: neither engine has gravity; the
//! floor acts through forces computed here before every step.
use crate::config::{PhysicsEngine, WorldConfig};
use crate::drive::{self, command_to_wheels};
use crate::engine::Engine;
use crate::fast::FastWorld;
pub use crate::geometry::Pose;
use crate::lidar::beam_offsets;
use crate::noise::{self, FastRng, SimRng};
use crate::rapier::RapierWorld;
use crate::snapshot::{BoxShot, RobotShot, Snapshot};
use rand::SeedableRng;

/// A robot, by insertion order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RobotId(pub usize);

/// A box, by insertion order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BoxId(pub usize);

#[derive(Clone, Debug)]
struct Robot {
    /// Commanded wheel speeds (m/s), held until changed.
    wheels: (f64, f64),
    /// Per-episode wheel bias factors.
    bias: (f64, f64),
    /// Integral state of the wheel speed controller.
    integral: drive::DriveIntegral,
}

#[derive(Clone, Debug)]
struct BoxBody {
    size: f64,
    mass: f64,
    /// Delivered: no longer simulated or seen.
    removed: bool,
    /// Pose when removed (drawn faded).
    last_pose: Pose,
}

/// The physical world. `Clone` is the cheap episode reset: prepare a world once,
/// clone it per episode, `reseed` the clone.
#[derive(Clone)]
pub struct World {
    cfg: WorldConfig,
    /// The bodies, contacts and ray casts, behind one trait (one indirect call
    /// per query; `forage bench`'s engines section puts the cost in the noise).
    engine: Box<dyn Engine>,
    robots: Vec<Robot>,
    boxes: Vec<BoxBody>,
    beams: Vec<f64>,
    streams: Streams,
    time: f64,
    steps: u64,
}

/// An episode's two random streams, both from its seed: `motion` (wheel biases and
/// per-step wheel noise) and `lidar` (LiDAR noise: extra scans never change
/// motion). The rapier engine keeps ChaCha8 (streams 0 and 1), the generator its
/// published results were measured with; the fast engine draws from xoshiro256++
/// (the LiDAR stream 2¹²⁸ draws further on), a third of the instructions per draw.
#[derive(Clone)]
#[allow(clippy::large_enum_variant)] // one per world; a box would cost a pointer chase per draw
enum Streams {
    ChaCha { motion: SimRng, lidar: SimRng },
    Xoshiro { motion: FastRng, lidar: FastRng },
}

impl Streams {
    fn new(engine: PhysicsEngine, seed: u64) -> Streams {
        match engine {
            PhysicsEngine::Rapier => {
                let stream = |k| {
                    let mut r = SimRng::seed_from_u64(seed);
                    r.set_stream(k);
                    r
                };
                Streams::ChaCha {
                    motion: stream(0),
                    lidar: stream(1),
                }
            }
            PhysicsEngine::Fast => {
                let motion = FastRng::seed_from_u64(seed);
                let mut lidar = motion.clone();
                lidar.jump();
                Streams::Xoshiro { motion, lidar }
            }
        }
    }
}

/// Runs `$body` with `$r` bound to stream `$field` of `$streams`, whichever
/// generator it is (one `match`, outside the draws).
macro_rules! with_stream {
    ($streams:expr, $field:ident, $r:ident => $body:expr) => {
        match &mut $streams {
            Streams::ChaCha { $field: $r, .. } => $body,
            Streams::Xoshiro { $field: $r, .. } => $body,
        }
    };
}

/// Coulomb floor friction on a box moving at (vx, vy) spinning at ω: force against
/// the motion and torque against the spin, each capped at what stops the box within
/// this step (so friction alone cannot reverse it). The torque is exactly 0 at ω = 0.
fn box_floor_friction(
    cfg: &WorldConfig,
    mass: f64,
    size: f64,
    (vx, vy, omega): (f64, f64, f64),
) -> (f64, f64, f64) {
    let dt = cfg.physics.dt;
    let bc = &cfg.boxes;
    let speed = (vx * vx + vy * vy).sqrt();
    let f_max = bc.floor_friction * mass * cfg.physics.gravity;
    let (mut fx, mut fy) = (0.0, 0.0);
    if speed > 0.0 {
        let f = f_max.min(mass * speed / dt);
        fx = -f * vx / speed;
        fy = -f * vy / speed;
    }
    let inertia = mass * size * size / 6.0;
    let t_max = f_max * bc.spin_friction_arm * size;
    let torque = -omega.signum() * t_max.min(inertia * omega.abs() / dt);
    (fx, fy, if omega == 0.0 { 0.0 } else { torque })
}

impl World {
    /// Like [`World::new`], after checking `cfg` with [`WorldConfig::validate`].
    pub fn try_new(cfg: &WorldConfig) -> Result<World, crate::config::ConfigError> {
        cfg.validate()?;
        Ok(World::new(cfg))
    }

    /// A world with walls, no robots or boxes, on the engine
    /// `cfg.physics.engine`. `cfg` should have passed [`WorldConfig::validate`] (see
    /// [`World::try_new`]); values are used as given. Ids passed to the other
    /// methods must come from this world (else they panic).
    pub fn new(cfg: &WorldConfig) -> World {
        let engine: Box<dyn Engine> = match cfg.physics.engine {
            PhysicsEngine::Rapier => Box::new(RapierWorld::new(cfg)),
            PhysicsEngine::Fast => Box::new(FastWorld::new(cfg)),
        };
        World {
            cfg: cfg.clone(),
            engine,
            robots: Vec::new(),
            boxes: Vec::new(),
            beams: beam_offsets(&cfg.lidar),
            streams: Streams::new(cfg.physics.engine, 0),
            time: 0.0,
            steps: 0,
        }
    }

    /// The engine this world runs on.
    pub fn engine(&self) -> PhysicsEngine {
        self.engine.kind()
    }

    /// Add a robot at `pose`, at rest with zero wheel command. Its wheel bias is drawn
    /// from the current random stream (`reseed` redraws all biases).
    pub fn add_robot(&mut self, pose: Pose) -> RobotId {
        let (r, m) = (self.cfg.robot.radius, self.cfg.robot.mass);
        self.engine.add_robot(pose, r, m);
        let an = &self.cfg.noise.actuator;
        let bias = with_stream!(self.streams, motion, g => noise::wheel_bias(an, g));
        self.robots.push(Robot {
            wheels: (0.0, 0.0),
            bias,
            integral: drive::DriveIntegral::default(),
        });
        RobotId(self.robots.len() - 1)
    }

    /// Add a square box of side `size` (m) and `mass` (kg) at `pose`, at rest. A size
    /// or mass that is not a finite positive number is replaced by the config's
    /// default (`boxes.size` / `boxes.mass`) rather than breaking the physics.
    pub fn add_box(&mut self, pose: Pose, size: f64, mass: f64) -> BoxId {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let size = if ok(size) { size } else { self.cfg.boxes.size };
        let mass = if ok(mass) { mass } else { self.cfg.boxes.mass };
        self.engine.add_box(pose, size, mass);
        self.boxes.push(BoxBody {
            size,
            mass,
            removed: false,
            last_pose: pose,
        });
        BoxId(self.boxes.len() - 1)
    }

    /// Teleport a robot, with zero velocity.
    pub fn set_robot_pose(&mut self, id: RobotId, pose: Pose) {
        self.robots[id.0].integral = drive::DriveIntegral::default();
        self.engine.set_robot_pose(id.0, pose);
    }

    /// Teleport a box, with zero velocity.
    pub fn set_box_pose(&mut self, id: BoxId, pose: Pose) {
        self.engine.set_box_pose(id.0, pose);
        self.boxes[id.0].last_pose = pose;
    }

    /// Start new random streams for an episode: every noise draw and every robot's
    /// wheel bias come from `seed` only. Actuator and LiDAR noise use separate
    /// streams, so how often robots scan never changes how they move.
    pub fn reseed(&mut self, seed: u64) {
        self.streams = Streams::new(self.engine(), seed);
        let an = &self.cfg.noise.actuator;
        for r in &mut self.robots {
            r.bias = with_stream!(self.streams, motion, g => noise::wheel_bias(an, g));
        }
    }

    /// Command a robot's translation (m/s) and rotation (rad/s, CCW); converted to
    /// wheel speeds clipped to the maximum (turning first, see
    /// [`drive::command_to_wheels`]) and held until changed.
    pub fn set_command(&mut self, id: RobotId, vtrans: f64, vrot: f64) {
        let rc = &self.cfg.robot;
        self.robots[id.0].wheels =
            command_to_wheels(vtrans, vrot, rc.wheel_base, rc.max_wheel_speed);
    }

    /// Command wheel speeds directly (m/s), each clipped to ±max_wheel_speed (NaN → 0).
    pub fn set_wheel_speeds(&mut self, id: RobotId, vl: f64, vr: f64) {
        let m = self.cfg.robot.max_wheel_speed;
        let clip = |v: f64| if v.is_finite() { v.clamp(-m, m) } else { 0.0 };
        self.robots[id.0].wheels = (clip(vl), clip(vr));
    }

    /// The commanded wheel speeds (m/s) of a robot (before noise).
    pub fn wheel_speeds(&self, id: RobotId) -> (f64, f64) {
        self.robots[id.0].wheels
    }

    /// Advance one physics step of `dt` seconds.
    pub fn step(&mut self) {
        self.engine.begin_step();
        let dt = self.cfg.physics.dt;
        let rc = &self.cfg.robot;
        let an = &self.cfg.noise.actuator;
        let sin_cos = self.engine.sin_cos();
        for (i, r) in self.robots.iter_mut().enumerate() {
            let wheels = with_stream!(self.streams, motion, g => noise::noisy_wheels(an, r.wheels, r.bias, g));
            let Some(state) = self.engine.robot_state(i) else {
                continue;
            };
            let (fx, fy, t) = drive::body_forces(rc, dt, wheels, state, &mut r.integral, sin_cos);
            self.engine.set_robot_force(i, fx, fy, t);
        }
        for (k, bx) in self.boxes.iter().enumerate() {
            if bx.removed {
                continue;
            }
            let Some((vx, vy, omega, _)) = self.engine.box_state(k) else {
                continue;
            };
            let (fx, fy, t) = box_floor_friction(&self.cfg, bx.mass, bx.size, (vx, vy, omega));
            self.engine.set_box_force(k, fx, fy, t);
        }
        self.engine.step();
        self.steps += 1;
        self.time = self.steps as f64 * dt;
    }

    /// Physics time step (s).
    pub fn dt(&self) -> f64 {
        self.cfg.physics.dt
    }

    /// Simulated time since creation (s) (steps × dt; clones carry it on).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Number of physics steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Exact distances (m) along each beam of robot `id`, from its centre, to the
    /// nearest wall, robot or box (never itself, never the nest, never a delivered
    /// box); `range_max` when nothing is within range. `out` gets one value per beam
    /// (extra entries untouched).
    pub fn scan_exact(&mut self, id: RobotId, out: &mut [f64]) {
        let range = self.cfg.lidar.range_max;
        self.engine.scan_exact(id.0, &self.beams, range, out);
    }

    /// One LiDAR scan of robot `id`: [`World::scan_exact`] plus the beam-mixture noise
    /// when enabled. `out` should hold 13 values.
    pub fn scan(&mut self, id: RobotId, out: &mut [f64]) {
        self.scan_exact(id, out);
        let ln = &self.cfg.noise.lidar;
        if ln.enabled {
            let range = self.cfg.lidar.range_max;
            let n = self.beams.len();
            with_stream!(self.streams, lidar, g => {
                for o in out.iter_mut().take(n) {
                    *o = noise::lidar_reading(ln, *o, range, g);
                }
            });
        }
    }

    /// LiDAR beam directions relative to the heading (rad, CCW), in scan order.
    pub fn beam_angles(&self) -> &[f64] {
        &self.beams
    }

    /// Number of LiDAR beams.
    pub fn n_beams(&self) -> usize {
        self.beams.len()
    }

    /// A robot's pose.
    pub fn robot_pose(&self, id: RobotId) -> Pose {
        self.engine.robot_pose(id.0)
    }

    /// A robot's world-frame velocity: (vx, vy) (m/s) and spin ω (rad/s).
    pub fn robot_velocity(&self, id: RobotId) -> (f64, f64, f64) {
        self.engine.robot_velocity(id.0)
    }

    /// A box's pose (its last pose if it was removed).
    pub fn box_pose(&self, id: BoxId) -> Pose {
        let bx = &self.boxes[id.0];
        if bx.removed {
            bx.last_pose
        } else {
            self.engine.box_pose(id.0)
        }
    }

    /// A box's world-frame velocity: (vx, vy) (m/s) and spin ω (rad/s).
    pub fn box_velocity(&self, id: BoxId) -> (f64, f64, f64) {
        if self.boxes[id.0].removed {
            (0.0, 0.0, 0.0)
        } else {
            self.engine.box_velocity(id.0)
        }
    }

    /// A box's side (m).
    pub fn box_size(&self, id: BoxId) -> f64 {
        self.boxes[id.0].size
    }

    /// A box's mass (kg).
    pub fn box_mass(&self, id: BoxId) -> f64 {
        self.boxes[id.0].mass
    }

    /// Take a (delivered) box out of the world: no longer simulated, collided with or
    /// seen; it keeps its id and its last pose, and is drawn as delivered.
    pub fn remove_box(&mut self, id: BoxId) {
        if self.boxes[id.0].removed {
            return;
        }
        let pose = self.box_pose(id);
        let bx = &mut self.boxes[id.0];
        bx.removed = true;
        bx.last_pose = pose;
        self.engine.remove_box(id.0);
    }

    /// Whether a box was removed.
    pub fn box_removed(&self, id: BoxId) -> bool {
        self.boxes[id.0].removed
    }

    /// Number of robots.
    pub fn n_robots(&self) -> usize {
        self.robots.len()
    }

    /// Number of boxes ever added (removed ones included; ids stay valid).
    pub fn n_boxes(&self) -> usize {
        self.boxes.len()
    }

    /// The config this world was built from.
    pub fn config(&self) -> &WorldConfig {
        &self.cfg
    }

    /// A plain copy of the world now, for pictures and logs.
    pub fn snapshot(&self) -> Snapshot {
        let rr = self.cfg.robot.radius;
        Snapshot {
            time: self.time,
            arena_width: self.cfg.arena.width,
            arena_height: self.cfg.arena.height,
            robots: (0..self.robots.len())
                .map(|i| {
                    let p = self.robot_pose(RobotId(i));
                    RobotShot {
                        x: p.x,
                        y: p.y,
                        theta: p.theta,
                        radius: rr,
                    }
                })
                .collect(),
            boxes: (0..self.boxes.len())
                .map(|i| {
                    let p = self.box_pose(BoxId(i));
                    BoxShot {
                        x: p.x,
                        y: p.y,
                        theta: p.theta,
                        size: self.boxes[i].size,
                        delivered: self.boxes[i].removed,
                    }
                })
                .collect(),
        }
    }
}
