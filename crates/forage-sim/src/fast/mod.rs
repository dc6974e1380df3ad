//! The fast engine: rigid-body physics and ray casts specialised for this scene
//! (discs, oriented squares, four static walls), with the same model as the
//! rapier engine.
//!
//! *Why hand-written:* rapier2d is general (broad phase, islands, sleeping, handles,
//! a query pipeline) and pays for it on a scene of four bodies: 4.8 µs per physics
//! step for 3 robots + 1 box + 4 walls and ~280 ns per LiDAR ray, 89 % of an
//! episode (docs/PERFORMANCE.md, 2026-12-13). Here a step is a few hundred ns and a
//! ray a few ns: every pair is tested directly and every shape is analytic.
//!
//! One idea a file, as rapier and Box2D v3 lay theirs out:
//!
//! - `body`: the bodies (discs, squares) and their state; the walls.
//! - `broad_phase`: which pairs may touch; their contacts made afresh or recycled,
//!   prepared and warm-started.
//! - `contact`: the narrow phase, each pair's contact manifold.
//! - `solver`: the soft-step contact solver.
//! - `lidar`: the analytic ray casts.
//! - `trig`: a cheaper `sin_cos`.
//! - this file: [`FastWorld`], the stepping that ties them together, and its
//!   [`Engine`] face.
//!
//! The solver follows rapier 0.36's (itself Box2D v3's "soft step"): per step,
//! contacts are found once at the start and warm-started from the previous step's
//! impulses by feature id; then `physics.solver_iterations` substeps each
//! integrate the velocities (the explicit forces set by [`crate::World`]), apply
//! the warm start, solve the contacts with a soft (spring–damper) bias, integrate
//! the positions and relax without bias; after the substeps a restitution pass.
//! Bodies that no contact touches in a step take the substeps' motion in closed
//! form instead (the same symplectic Euler, summed). The softness, the largest
//! corrective speed and the speculative margin are rapier's defaults at
//! `length_unit = 0.1` (what the rapier engine runs with): contacts 30 Hz (60 Hz
//! against walls), damping ratio 10, at most 0.3 m/s of push-out, contacts from
//! 2 mm apart. Friction is Coulomb, solved in the relax pass only (rapier's
//! `friction_in_bias_pass = false`), `physics.contact_friction` for every pair
//! (rapier averages two equal coefficients); restitution `physics.restitution`,
//! for new contacts only (as rapier does). Everything is f64 (rapier: f32); no
//! allocation once the contact lists have grown to the scene; one thread, a fixed
//! order: deterministic.
mod body;
mod broad_phase;
mod contact;
mod grid;
mod lidar;
mod solver;
mod trig;

use crate::config::{PhysicsEngine, WorldConfig};
use crate::engine::{BodyState, Engine};
use crate::geometry::Pose;

use body::{wrap, Body, Shape, Walls};
use broad_phase::BroadPhase;
use grid::{Grid, GRID_MIN_BODIES};
use lidar::Scanner;
use solver::Solver;
use trig::sin_cos;

/// The specialised world: bodies in insertion order (robots and boxes mixed).
#[derive(Clone, Debug)]
pub(crate) struct FastWorld {
    bodies: Vec<Body>,
    /// Body index of each robot, in the world's order.
    robots: Vec<u32>,
    /// Body index of each box, in the world's order.
    boxes: Vec<u32>,
    walls: Walls,
    broad: BroadPhase,
    solver: Solver,
    scanner: Scanner,
    /// The bodies filed by cell, for scans of a crowd; stale after any move.
    grid: Grid,
    dt: f64,
}

impl FastWorld {
    /// Walls only.
    pub(crate) fn new(cfg: &WorldConfig) -> FastWorld {
        let walls = Walls {
            hw: cfg.arena.width / 2.0,
            hh: cfg.arena.height / 2.0,
        };
        FastWorld {
            bodies: Vec::new(),
            robots: Vec::new(),
            boxes: Vec::new(),
            walls,
            broad: BroadPhase::new(cfg, walls),
            solver: Solver::new(cfg),
            scanner: Scanner::new(&cfg.lidar),
            grid: Grid::default(),
            dt: cfg.physics.dt,
        }
    }

    fn add(&mut self, pose: Pose, shape: Shape, mass: f64, inertia: f64, bound: f64) -> u32 {
        self.bodies
            .push(Body::new(pose, shape, mass, inertia, bound));
        let n = self.bodies.len();
        self.broad.resize(n);
        self.grid.fresh = false;
        (n - 1) as u32
    }

    fn teleport(&mut self, i: u32, pose: Pose) {
        let b = &mut self.bodies[i as usize];
        b.x = pose.x;
        b.y = pose.y;
        b.th = wrap(pose.theta);
        (b.s, b.c) = sin_cos(b.th);
        b.vx = 0.0;
        b.vy = 0.0;
        b.w = 0.0;
        // The contacts of the old place do not describe the new one.
        self.broad.forget();
        self.grid.fresh = false;
    }

    fn state(&self, i: u32) -> Option<BodyState> {
        let b = &self.bodies[i as usize];
        Some((b.vx, b.vy, b.w, b.th))
    }

    fn set_force(&mut self, i: u32, fx: f64, fy: f64, torque: f64) {
        let b = &mut self.bodies[i as usize];
        b.fx = fx;
        b.fy = fy;
        b.torque = torque;
    }

    fn pose_of(&self, i: u32) -> Pose {
        let b = &self.bodies[i as usize];
        Pose::new(b.x, b.y, b.th)
    }

    fn velocity(&self, i: u32) -> (f64, f64, f64) {
        let b = &self.bodies[i as usize];
        (b.vx, b.vy, b.w)
    }
}

impl Engine for FastWorld {
    fn kind(&self) -> PhysicsEngine {
        PhysicsEngine::Fast
    }

    fn clone_box(&self) -> Box<dyn Engine> {
        Box::new(self.clone())
    }

    fn add_robot(&mut self, pose: Pose, radius: f64, mass: f64) {
        let i = self.add(
            pose,
            Shape::Disc(radius),
            mass,
            0.5 * mass * radius * radius,
            radius,
        );
        self.robots.push(i);
    }

    fn add_box(&mut self, pose: Pose, size: f64, mass: f64) {
        let h = size / 2.0;
        let i = self.add(
            pose,
            Shape::Square(h),
            mass,
            mass * size * size / 6.0,
            h * std::f64::consts::SQRT_2,
        );
        self.boxes.push(i);
    }

    fn set_robot_pose(&mut self, i: usize, pose: Pose) {
        self.teleport(self.robots[i], pose);
    }

    fn set_box_pose(&mut self, k: usize, pose: Pose) {
        self.teleport(self.boxes[k], pose);
    }

    fn robot_state(&self, i: usize) -> Option<BodyState> {
        self.state(self.robots[i])
    }

    fn box_state(&self, k: usize) -> Option<BodyState> {
        self.state(self.boxes[k])
    }

    fn set_robot_force(&mut self, i: usize, fx: f64, fy: f64, torque: f64) {
        self.set_force(self.robots[i], fx, fy, torque);
    }

    fn set_box_force(&mut self, k: usize, fx: f64, fy: f64, torque: f64) {
        self.set_force(self.boxes[k], fx, fy, torque);
    }

    fn sin_cos(&self) -> fn(f64) -> (f64, f64) {
        sin_cos
    }

    /// Advance one step of `dt`.
    fn step(&mut self) {
        self.grid.fresh = false;
        for b in &mut self.bodies {
            (b.x0, b.y0, b.th0, b.qc, b.qs) = (b.x, b.y, b.th, 1.0, 0.0);
            b.touched = false;
        }
        self.broad.collide(&self.bodies);
        for c in &self.broad.contacts {
            self.bodies[c.a as usize].touched = true;
            if !c.is_static {
                self.bodies[c.b as usize].touched = true;
            }
        }
        let n = self.solver.substeps as f64;
        let h = self.dt / n;
        // A body no contact touches moves under its constant forces alone: the
        // substeps' symplectic Euler in closed form (v_k = v₀ + k·h·a,
        // x_n = x₀ + n·h·v₀ + h²·a·n(n+1)/2), the same motion in a few operations.
        let (t, q) = (self.dt, h * h * n * (n + 1.0) / 2.0);
        for b in self.bodies.iter_mut().filter(|b| b.enabled && !b.touched) {
            let (ax, ay, al) = (b.fx * b.inv_m, b.fy * b.inv_m, b.torque * b.inv_i);
            b.x += t * b.vx + q * ax;
            b.y += t * b.vy + q * ay;
            b.th += t * b.w + q * al;
            b.vx += t * ax;
            b.vy += t * ay;
            b.w += t * al;
        }
        let contacts = &mut self.broad.contacts;
        if !contacts.is_empty() {
            self.solver.solve_contacts(&mut self.bodies, contacts, h);
        }
        if self.solver.restitution > 0.0 {
            self.solver.apply_restitution(&mut self.bodies, contacts);
        }
        for b in &mut self.bodies {
            b.th = wrap(b.th);
            // Discs need no orientation in contacts; a scan takes its own sin_cos.
            if let Shape::Square(_) = b.shape {
                (b.s, b.c) = sin_cos(b.th);
            }
        }
    }

    fn scan_exact(&mut self, i: usize, _beams: &[f64], range: f64, out: &mut [f64]) {
        // The scanner holds the same offsets as `_beams`, precomputed as unit vectors.
        let own = self.robots[i] as usize;
        let grid = if self.bodies.len() > GRID_MIN_BODIES {
            if !self.grid.fresh {
                self.grid.build(&self.bodies, self.walls);
            }
            Some(&self.grid)
        } else {
            None
        };
        self.scanner
            .scan(&self.bodies, own, self.walls, range, grid, out);
    }

    fn robot_pose(&self, i: usize) -> Pose {
        self.pose_of(self.robots[i])
    }

    fn box_pose(&self, k: usize) -> Pose {
        self.pose_of(self.boxes[k])
    }

    fn robot_velocity(&self, i: usize) -> (f64, f64, f64) {
        self.velocity(self.robots[i])
    }

    fn box_velocity(&self, k: usize) -> (f64, f64, f64) {
        self.velocity(self.boxes[k])
    }

    fn remove_box(&mut self, k: usize) {
        self.grid.fresh = false;
        let b = &mut self.bodies[self.boxes[k] as usize];
        b.enabled = false;
        b.vx = 0.0;
        b.vy = 0.0;
        b.w = 0.0;
    }
}
