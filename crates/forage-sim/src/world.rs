//! The world: rapier2d bodies for walls, robots and boxes, stepped with explicit
//! floor friction and wheel forces, plus LiDAR ray casts.
//!
//! The public API is f64 and SI; rapier runs in f32 inside. Top-down: the engine's
//! gravity is zero, and the floor acts through forces this module adds every step.
use crate::config::WorldConfig;
use crate::drive::{self, command_to_wheels};
use crate::lidar::beam_offsets;
use crate::noise::{self, SimRng};
use crate::snapshot::{BoxShot, RobotShot, Snapshot};
use rand::SeedableRng;
use rapier2d::prelude::*;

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

/// A robot, by insertion order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct RobotId(pub usize);

/// A box, by insertion order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct BoxId(pub usize);

#[derive(Clone, Debug)]
struct Robot {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    /// Commanded wheel speeds (m/s), held until changed.
    wheels: (f64, f64),
    /// Per-episode wheel bias factors.
    bias: (f64, f64),
    /// Integral state of the wheel speed controller.
    integral: drive::DriveIntegral,
}

#[derive(Clone, Debug)]
struct BoxBody {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    size: f64,
    mass: f64,
    /// Delivered: no longer simulated or seen.
    removed: bool,
    /// Pose when removed (drawn faded).
    last_pose: Pose,
}

/// The physical world. `Clone` is the cheap episode reset: prepare a world once,
/// clone it per episode, `reseed` the clone.
pub struct World {
    cfg: WorldConfig,
    params: IntegrationParameters,
    pipeline: PhysicsPipeline,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    robots: Vec<Robot>,
    boxes: Vec<BoxBody>,
    beams: Vec<f64>,
    /// Wheel biases and per-step wheel noise (stream 0 of the episode seed).
    rng: SimRng,
    /// LiDAR noise (stream 1 of the episode seed): extra scans never change motion.
    lidar_rng: SimRng,
    time: f64,
    steps: u64,
    /// Bodies were added, moved or removed since the last step: the ray-cast
    /// structures must be refreshed before the next scan.
    dirty: bool,
}

impl Clone for World {
    fn clone(&self) -> World {
        World {
            cfg: self.cfg.clone(),
            params: self.params,
            // The pipeline holds only scratch buffers (not Clone); a fresh one gives
            // the same results.
            pipeline: new_pipeline(),
            islands: self.islands.clone(),
            broad_phase: self.broad_phase.clone(),
            narrow_phase: self.narrow_phase.clone(),
            bodies: self.bodies.clone(),
            colliders: self.colliders.clone(),
            impulse_joints: self.impulse_joints.clone(),
            multibody_joints: self.multibody_joints.clone(),
            soft_bodies: self.soft_bodies.clone(),
            ccd: self.ccd.clone(),
            robots: self.robots.clone(),
            boxes: self.boxes.clone(),
            beams: self.beams.clone(),
            rng: self.rng.clone(),
            lidar_rng: self.lidar_rng.clone(),
            time: self.time,
            steps: self.steps,
            dirty: self.dirty,
        }
    }
}

fn new_pipeline() -> PhysicsPipeline {
    let mut p = PhysicsPipeline::new();
    // Benchmark counters cost time every step; we never read them.
    p.counters.disable();
    p
}

/// Stream `stream` of the episode seed `seed`.
fn episode_stream(seed: u64, stream: u64) -> SimRng {
    let mut r = SimRng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

fn v2(x: f64, y: f64) -> Vector {
    Vector::new(x as f32, y as f32)
}

impl World {
    /// Like [`World::new`], after checking `cfg` with [`WorldConfig::validate`].
    pub fn try_new(cfg: &WorldConfig) -> Result<World, crate::ConfigError> {
        cfg.validate()?;
        Ok(World::new(cfg))
    }

    /// A world with walls and the nest, no robots or boxes. `cfg` should have passed
    /// [`WorldConfig::validate`] (see [`World::try_new`]); values are used as given.
    /// Ids passed to the other methods must come from this world (else they panic).
    pub fn new(cfg: &WorldConfig) -> World {
        let params = IntegrationParameters {
            dt: cfg.physics.dt as f32,
            // Objects are ~0.1 m: scale rapier's tolerances (slop 0.5 mm instead of 5 mm).
            length_unit: 0.1,
            num_solver_iterations: cfg.physics.solver_iterations.max(1),
            ..IntegrationParameters::default()
        };
        let mut w = World {
            cfg: cfg.clone(),
            params,
            pipeline: new_pipeline(),
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            robots: Vec::new(),
            boxes: Vec::new(),
            beams: beam_offsets(&cfg.lidar),
            rng: episode_stream(0, 0),
            lidar_rng: episode_stream(0, 1),
            time: 0.0,
            steps: 0,
            dirty: true,
        };
        let a = &cfg.arena;
        let (hw, hh, t) = (a.width / 2.0, a.height / 2.0, a.wall_thickness);
        // Four walls whose inner faces are the arena edges; the corners overlap.
        let walls = [
            (0.0, hh + t / 2.0, hw + t, t / 2.0),
            (0.0, -hh - t / 2.0, hw + t, t / 2.0),
            (hw + t / 2.0, 0.0, t / 2.0, hh + t),
            (-hw - t / 2.0, 0.0, t / 2.0, hh + t),
        ];
        for (x, y, ex, ey) in walls {
            let c = ColliderBuilder::cuboid(ex as f32, ey as f32)
                .translation(v2(x, y))
                .friction(cfg.physics.contact_friction as f32)
                .restitution(cfg.physics.restitution as f32)
                .build();
            w.colliders.insert(c);
        }
        w
    }

    /// Add a robot at `pose`, at rest with zero wheel command. Its wheel bias is drawn
    /// from the current random stream (`reseed` redraws all biases).
    pub fn add_robot(&mut self, pose: Pose) -> RobotId {
        let rc = &self.cfg.robot;
        let body = RigidBodyBuilder::dynamic()
            .translation(v2(pose.x, pose.y))
            .rotation(pose.theta as f32)
            .can_sleep(false)
            .build();
        let body = self.bodies.insert(body);
        let col = ColliderBuilder::ball(rc.radius as f32)
            .mass(rc.mass as f32)
            .friction(self.cfg.physics.contact_friction as f32)
            .restitution(self.cfg.physics.restitution as f32)
            .build();
        let collider = self
            .colliders
            .insert_with_parent(col, body, &mut self.bodies);
        let bias = noise::wheel_bias(&self.cfg.noise.actuator, &mut self.rng);
        self.dirty = true;
        self.robots.push(Robot {
            body,
            collider,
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
        let body = RigidBodyBuilder::dynamic()
            .translation(v2(pose.x, pose.y))
            .rotation(pose.theta as f32)
            .can_sleep(false)
            .build();
        let body = self.bodies.insert(body);
        let col = ColliderBuilder::cuboid((size / 2.0) as f32, (size / 2.0) as f32)
            .mass(mass as f32)
            .friction(self.cfg.physics.contact_friction as f32)
            .restitution(self.cfg.physics.restitution as f32)
            .build();
        let collider = self
            .colliders
            .insert_with_parent(col, body, &mut self.bodies);
        self.dirty = true;
        self.boxes.push(BoxBody {
            body,
            collider,
            size,
            mass,
            removed: false,
            last_pose: pose,
        });
        BoxId(self.boxes.len() - 1)
    }

    fn teleport(&mut self, h: RigidBodyHandle, pose: Pose) {
        if let Some(b) = self.bodies.get_mut(h) {
            b.set_position(Pose2::new(v2(pose.x, pose.y), pose.theta as f32), true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(0.0, true);
        }
        self.dirty = true;
    }

    /// Teleport a robot, with zero velocity.
    pub fn set_robot_pose(&mut self, id: RobotId, pose: Pose) {
        let h = self.robots[id.0].body;
        self.robots[id.0].integral = drive::DriveIntegral::default();
        self.teleport(h, pose);
    }

    /// Teleport a box, with zero velocity.
    pub fn set_box_pose(&mut self, id: BoxId, pose: Pose) {
        let h = self.boxes[id.0].body;
        self.teleport(h, pose);
        self.boxes[id.0].last_pose = pose;
    }

    /// Start new random streams for an episode: every noise draw and every robot's
    /// wheel bias come from `seed` only. Actuator and LiDAR noise use separate
    /// streams, so how often robots scan never changes how they move.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = episode_stream(seed, 0);
        self.lidar_rng = episode_stream(seed, 1);
        for i in 0..self.robots.len() {
            self.robots[i].bias = noise::wheel_bias(&self.cfg.noise.actuator, &mut self.rng);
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
        // Same collision state whether or not a scan came first after a teleport.
        self.refresh_queries();
        let dt = self.cfg.physics.dt;
        let g = self.cfg.physics.gravity;
        let rc = self.cfg.robot.clone();
        let an = &self.cfg.noise.actuator;
        for r in &mut self.robots {
            let (vl, vr) = noise::noisy_wheels(an, r.wheels, r.bias, &mut self.rng);
            let Some(b) = self.bodies.get_mut(r.body) else {
                continue;
            };
            let v = b.linvel();
            let (vx, vy) = (v.x as f64, v.y as f64);
            let omega = b.angvel() as f64;
            let theta = b.rotation().angle() as f64;
            // Torque first, to predict the spin over this step: the body frame for
            // the forces is the heading at mid-step, which is the direction of the
            // exact chord of equation (1).
            let (_, w_t) = drive::wheels_to_twist(vl, vr, rc.wheel_base);
            let tau = rc.drive_time_constant.max(dt);
            let w_pred = omega + (w_t - omega) * (dt / tau);
            let phi = theta + 0.5 * w_pred * dt;
            let (s, c) = phi.sin_cos();
            let v_fwd = vx * c + vy * s;
            let v_lat = -vx * s + vy * c;
            let f = drive::wheel_forces(&rc, dt, vl, vr, v_fwd, v_lat, omega, &mut r.integral);
            let fx = f.forward * c - f.lateral * s;
            let fy = f.forward * s + f.lateral * c;
            // add_force accumulates across steps in rapier 0.36: reset first.
            b.reset_forces(false);
            b.reset_torques(false);
            b.add_force(v2(fx, fy), true);
            b.add_torque(f.torque as f32, true);
        }
        let bc = &self.cfg.boxes;
        for bx in &self.boxes {
            if bx.removed {
                continue;
            }
            let Some(b) = self.bodies.get_mut(bx.body) else {
                continue;
            };
            let v = b.linvel();
            let (vx, vy) = (v.x as f64, v.y as f64);
            let speed = (vx * vx + vy * vy).sqrt();
            let omega = b.angvel() as f64;
            // Coulomb floor friction against the motion, never more than what stops
            // the box within this step (so friction alone cannot reverse it).
            let f_max = bc.floor_friction * bx.mass * g;
            let (mut fx, mut fy) = (0.0, 0.0);
            if speed > 0.0 {
                let f = f_max.min(bx.mass * speed / dt);
                fx = -f * vx / speed;
                fy = -f * vy / speed;
            }
            let inertia = bx.mass * bx.size * bx.size / 6.0;
            let t_max = f_max * bc.spin_friction_arm * bx.size;
            let torque = -omega.signum() * t_max.min(inertia * omega.abs() / dt);
            b.reset_forces(false);
            b.reset_torques(false);
            b.add_force(v2(fx, fy), true);
            b.add_torque(if omega == 0.0 { 0.0 } else { torque as f32 }, true);
        }
        self.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
        self.dirty = false;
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

    /// Bring the ray-cast structures up to date after bodies were added, moved or
    /// removed without a step (rapier updates them only inside a step).
    fn refresh_queries(&mut self) {
        if !self.dirty {
            return;
        }
        CollisionPipeline::new().step(
            self.params.prediction_distance(),
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &(),
            &(),
        );
        self.dirty = false;
    }

    /// Exact distances (m) along each beam of robot `id`, from its centre, to the
    /// nearest wall, robot or box (never itself, never the nest, never a delivered
    /// box); `range_max` when nothing is within range. `out` gets one value per beam
    /// (extra entries untouched).
    pub fn scan_exact(&mut self, id: RobotId, out: &mut [f64]) {
        self.refresh_queries();
        let r = &self.robots[id.0];
        let Some(b) = self.bodies.get(r.body) else {
            return;
        };
        let origin = b.translation();
        let theta = b.rotation().angle() as f64;
        let range = self.cfg.lidar.range_max;
        let enabled = |_h: ColliderHandle, c: &Collider| c.is_enabled();
        let filter = QueryFilter::default()
            .exclude_collider(r.collider)
            .predicate(&enabled);
        let qp = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            filter,
        );
        for (o, &off) in out.iter_mut().zip(&self.beams) {
            let (s, c) = (theta + off).sin_cos();
            let ray = Ray::new(origin, v2(c, s));
            *o = match qp.cast_ray(&ray, range as f32, true) {
                Some((_, toi)) => (toi as f64).min(range),
                None => range,
            };
        }
    }

    /// One LiDAR scan of robot `id`: [`World::scan_exact`] plus the beam-mixture noise
    /// when enabled. `out` should hold 13 values.
    pub fn scan(&mut self, id: RobotId, out: &mut [f64]) {
        self.scan_exact(id, out);
        let ln = &self.cfg.noise.lidar;
        if ln.enabled {
            let range = self.cfg.lidar.range_max;
            for o in out.iter_mut().take(self.beams.len()) {
                *o = noise::lidar_reading(ln, *o, range, &mut self.lidar_rng);
            }
        }
    }

    /// Number of LiDAR beams.
    pub fn n_beams(&self) -> usize {
        self.beams.len()
    }

    fn pose_of(&self, h: RigidBodyHandle) -> Pose {
        match self.bodies.get(h) {
            Some(b) => {
                let t = b.translation();
                Pose::new(t.x as f64, t.y as f64, b.rotation().angle() as f64)
            }
            None => Pose::new(f64::NAN, f64::NAN, f64::NAN),
        }
    }

    /// A robot's pose.
    pub fn robot_pose(&self, id: RobotId) -> Pose {
        self.pose_of(self.robots[id.0].body)
    }

    /// A robot's world-frame velocity: (vx, vy) (m/s) and spin ω (rad/s).
    pub fn robot_velocity(&self, id: RobotId) -> (f64, f64, f64) {
        match self.bodies.get(self.robots[id.0].body) {
            Some(b) => {
                let v = b.linvel();
                (v.x as f64, v.y as f64, b.angvel() as f64)
            }
            None => (0.0, 0.0, 0.0),
        }
    }

    /// A box's pose (its last pose if it was removed).
    pub fn box_pose(&self, id: BoxId) -> Pose {
        let bx = &self.boxes[id.0];
        if bx.removed {
            bx.last_pose
        } else {
            self.pose_of(bx.body)
        }
    }

    /// A box's world-frame velocity: (vx, vy) (m/s) and spin ω (rad/s).
    pub fn box_velocity(&self, id: BoxId) -> (f64, f64, f64) {
        let bx = &self.boxes[id.0];
        match self.bodies.get(bx.body) {
            Some(b) if !bx.removed => {
                let v = b.linvel();
                (v.x as f64, v.y as f64, b.angvel() as f64)
            }
            _ => (0.0, 0.0, 0.0),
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

    /// Whether the box's centre is inside the nest circle.
    pub fn box_in_nest(&self, id: BoxId) -> bool {
        let p = self.box_pose(id);
        let n = &self.cfg.nest;
        (p.x - n.x).hypot(p.y - n.y) <= n.radius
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
        if let Some(b) = self.bodies.get_mut(bx.body) {
            b.set_enabled(false);
        }
        if let Some(c) = self.colliders.get_mut(bx.collider) {
            c.set_enabled(false);
        }
        self.dirty = true;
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
            nest: (self.cfg.nest.x, self.cfg.nest.y, self.cfg.nest.radius),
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
