//! The rapier2d engine behind [`crate::World`] (its [`Engine`]): rigid bodies and colliders for
//! walls, robots and boxes, its contact solver, and ray casts through its query
//! pipeline. rapier runs in f32; values cross this module's boundary as f64.
//!
//! Top-down: the engine's gravity is zero, and the floor acts through the forces
//! [`crate::World`] computes and sets here before every step.
use crate::config::PhysicsEngine;
use crate::config::WorldConfig;
use crate::engine::{BodyState, Engine};
use crate::geometry::{wall_boxes, Pose};
use rapier2d::prelude::*;

/// rapier's state for one world; robots and boxes by insertion index.
pub(crate) struct RapierWorld {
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
    robots: Vec<(RigidBodyHandle, ColliderHandle)>,
    boxes: Vec<(RigidBodyHandle, ColliderHandle)>,
    friction: f32,
    restitution: f32,
    /// Bodies were added, moved or removed since the last step: the ray-cast
    /// structures must be refreshed before the next scan.
    dirty: bool,
}

impl Clone for RapierWorld {
    fn clone(&self) -> RapierWorld {
        RapierWorld {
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
            friction: self.friction,
            restitution: self.restitution,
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

fn v2(x: f64, y: f64) -> Vector {
    Vector::new(x as f32, y as f32)
}

impl RapierWorld {
    /// Walls only.
    pub(crate) fn new(cfg: &WorldConfig) -> RapierWorld {
        let params = IntegrationParameters {
            dt: cfg.physics.dt as f32,
            // Objects are ~0.1 m: scale rapier's tolerances (slop 0.5 mm instead of 5 mm).
            length_unit: 0.1,
            num_solver_iterations: cfg.physics.solver_iterations.max(1),
            ..IntegrationParameters::default()
        };
        let mut w = RapierWorld {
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
            friction: cfg.physics.contact_friction as f32,
            restitution: cfg.physics.restitution as f32,
            dirty: true,
        };
        for (x, y, ex, ey) in wall_boxes(&cfg.arena) {
            let c = ColliderBuilder::cuboid(ex as f32, ey as f32)
                .translation(v2(x, y))
                .friction(w.friction)
                .restitution(w.restitution)
                .build();
            w.colliders.insert(c);
        }
        w
    }

    fn add_body(&mut self, pose: Pose, col: ColliderBuilder) -> (RigidBodyHandle, ColliderHandle) {
        let body = RigidBodyBuilder::dynamic()
            .translation(v2(pose.x, pose.y))
            .rotation(pose.theta as f32)
            .can_sleep(false)
            .build();
        let body = self.bodies.insert(body);
        let col = col
            .friction(self.friction)
            .restitution(self.restitution)
            .build();
        let collider = self
            .colliders
            .insert_with_parent(col, body, &mut self.bodies);
        self.dirty = true;
        (body, collider)
    }

    fn teleport(&mut self, h: RigidBodyHandle, pose: Pose) {
        if let Some(b) = self.bodies.get_mut(h) {
            b.set_position(Pose2::new(v2(pose.x, pose.y), pose.theta as f32), true);
            b.set_linvel(Vector::ZERO, true);
            b.set_angvel(0.0, true);
        }
        self.dirty = true;
    }

    /// (vx, vy, ω, θ) of a body, if it exists.
    fn state(&self, h: RigidBodyHandle) -> Option<BodyState> {
        let b = self.bodies.get(h)?;
        let v = b.linvel();
        Some((
            v.x as f64,
            v.y as f64,
            b.angvel() as f64,
            b.rotation().angle() as f64,
        ))
    }

    fn set_force(&mut self, h: RigidBodyHandle, fx: f64, fy: f64, torque: f64) {
        if let Some(b) = self.bodies.get_mut(h) {
            // add_force accumulates across steps in rapier 0.36: reset first.
            b.reset_forces(false);
            b.reset_torques(false);
            b.add_force(v2(fx, fy), true);
            b.add_torque(torque as f32, true);
        }
    }

    /// Bring the ray-cast structures up to date after bodies were added, moved or
    /// removed without a step (rapier updates them only inside a step).
    pub(crate) fn refresh_queries(&mut self) {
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

    fn pose_of(&self, h: RigidBodyHandle) -> Pose {
        match self.bodies.get(h) {
            Some(b) => {
                let t = b.translation();
                Pose::new(t.x as f64, t.y as f64, b.rotation().angle() as f64)
            }
            None => Pose::new(f64::NAN, f64::NAN, f64::NAN),
        }
    }

    fn velocity(&self, h: RigidBodyHandle) -> (f64, f64, f64) {
        match self.state(h) {
            Some((vx, vy, w, _)) => (vx, vy, w),
            None => (0.0, 0.0, 0.0),
        }
    }
}

impl Engine for RapierWorld {
    fn kind(&self) -> PhysicsEngine {
        PhysicsEngine::Rapier
    }

    fn clone_box(&self) -> Box<dyn Engine> {
        Box::new(self.clone())
    }

    fn add_robot(&mut self, pose: Pose, radius: f64, mass: f64) {
        let col = ColliderBuilder::ball(radius as f32).mass(mass as f32);
        let h = self.add_body(pose, col);
        self.robots.push(h);
    }

    fn add_box(&mut self, pose: Pose, size: f64, mass: f64) {
        let col =
            ColliderBuilder::cuboid((size / 2.0) as f32, (size / 2.0) as f32).mass(mass as f32);
        let h = self.add_body(pose, col);
        self.boxes.push(h);
    }

    fn set_robot_pose(&mut self, i: usize, pose: Pose) {
        self.teleport(self.robots[i].0, pose);
    }

    fn set_box_pose(&mut self, k: usize, pose: Pose) {
        self.teleport(self.boxes[k].0, pose);
    }

    fn robot_state(&self, i: usize) -> Option<BodyState> {
        self.state(self.robots[i].0)
    }

    fn box_state(&self, k: usize) -> Option<BodyState> {
        self.state(self.boxes[k].0)
    }

    fn set_robot_force(&mut self, i: usize, fx: f64, fy: f64, torque: f64) {
        self.set_force(self.robots[i].0, fx, fy, torque);
    }

    fn set_box_force(&mut self, k: usize, fx: f64, fy: f64, torque: f64) {
        self.set_force(self.boxes[k].0, fx, fy, torque);
    }

    fn begin_step(&mut self) {
        self.refresh_queries();
    }

    fn sin_cos(&self) -> fn(f64) -> (f64, f64) {
        f64::sin_cos
    }

    fn step(&mut self) {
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
    }

    fn scan_exact(&mut self, i: usize, beams: &[f64], range: f64, out: &mut [f64]) {
        self.refresh_queries();
        let (body, own) = self.robots[i];
        let Some(b) = self.bodies.get(body) else {
            return;
        };
        let origin = b.translation();
        let theta = b.rotation().angle() as f64;
        let enabled = |_h: ColliderHandle, c: &Collider| c.is_enabled();
        let filter = QueryFilter::default()
            .exclude_collider(own)
            .predicate(&enabled);
        let qp = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            filter,
        );
        for (o, &off) in out.iter_mut().zip(beams) {
            let (s, c) = (theta + off).sin_cos();
            let ray = Ray::new(origin, v2(c, s));
            *o = match qp.cast_ray(&ray, range as f32, true) {
                Some((_, toi)) => (toi as f64).min(range),
                None => range,
            };
        }
    }

    fn robot_pose(&self, i: usize) -> Pose {
        self.pose_of(self.robots[i].0)
    }

    fn box_pose(&self, k: usize) -> Pose {
        self.pose_of(self.boxes[k].0)
    }

    fn robot_velocity(&self, i: usize) -> (f64, f64, f64) {
        self.velocity(self.robots[i].0)
    }

    fn box_velocity(&self, k: usize) -> (f64, f64, f64) {
        self.velocity(self.boxes[k].0)
    }

    fn remove_box(&mut self, k: usize) {
        let (body, collider) = self.boxes[k];
        if let Some(b) = self.bodies.get_mut(body) {
            b.set_enabled(false);
        }
        if let Some(c) = self.colliders.get_mut(collider) {
            c.set_enabled(false);
        }
        self.dirty = true;
    }
}
