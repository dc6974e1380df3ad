//! The foraging scenario (paper §2.3), one episode: robots start in the nest,
//! boxes lie at random reachable places, a policy moves the formation, the
//! fuzzy controllers move the robots; the reward is equation (7). Its config
//! is in `foraging/config.rs`, its observation terms in
//! `foraging/observation.rs`, its scripted driver in `foraging/scripted.rs`.
//! Several boxes (Figure 8) are `task.boxes`, delivered one after another.
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::potential;
use crate::config::Config;
use crate::episode::Trace;
use crate::error::EnvError;
use crate::learn::{Env, Step};
use crate::observation::ObsTerm;
use crate::scenario::{Done, Scenario};
use crate::sim::{BoxId, Pose, World, WorldConfig};
use crate::swarm::{range_bearing, wrap_angle, Controller, Safety, Swarm, SwarmConfig};

mod config;
mod observation;
mod scripted;

pub use config::{NestConfig, Progress, RotationObs, TaskConfig};
pub use observation::{observation_markdown, observation_record, OBS_DIM, TERMS};
pub use scripted::ScriptedDriver;

/// What one episode did.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// The seed the episode was reset with.
    pub seed: u64,
    /// Every box reached the nest.
    pub success: bool,
    /// Boxes delivered.
    pub delivered: usize,
    /// Macro steps taken.
    pub steps: usize,
    /// Distance (m) from the current (last undelivered) box to the nest centre at the end; 0 on success.
    pub final_distance: f64,
    /// Undiscounted sum of rewards.
    pub ret: f64,
    /// Macro steps per case of equation (7), indexed by `RewardCase::index`
    /// (goal, approach, push, other).
    #[serde(default)]
    pub case_steps: [usize; 4],
    /// The first macro step (1-based) that ended with the swarm at the first box;
    /// `None` if it never got there.
    #[serde(default)]
    pub reached_box: Option<usize>,
    /// What the formation did, step by step (issue #17's behaviour measures).
    #[serde(default)]
    pub behaviour: Behaviour,
    /// Contacts and speeds near obstacles (issue #35's safety measures).
    #[serde(default)]
    pub safety: Safety,
}

/// Per-episode counts of what the formation did: whether the policy's outputs
/// sat at their clip limits, whether the box was inside the U while it moved
/// home, and whether the potential U of equation (8) did its job (withheld the
/// approach reward on the nest side; where the swarm first touched the box).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Behaviour {
    /// Macro steps with at least one of the three outputs at its limit (|a| ≥ 0.99, or not finite).
    pub clipped_steps: usize,
    /// Macro steps ending with the box centre inside the formation's circle.
    pub in_u_steps: usize,
    /// … of which the box also moved toward the nest (by more than `improve_eps`).
    pub in_u_homeward_steps: usize,
    /// Macro steps away from the box in which the swarm came closer to it
    /// (equation (7)'s approach, before the potential's test).
    pub approach_moves: usize,
    /// … of which the potential (≥ ε) withheld the +1.
    pub withheld_steps: usize,
    /// At the first step at the first box: the angle (degrees, 0–180) at the box
    /// between the nest and the swarm's centroid; 180 = the side away from the nest.
    pub first_touch_deg: Option<f64>,
}

/// Which case of equation (7) a step fell into (for tests and logs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RewardCase {
    /// The box reached the goal: +100.
    Goal,
    /// Not at the box, closer to it, potential below ε: +1.
    Approach,
    /// At the box and the box closer to the goal: +5.
    Push,
    /// Anything else: −1.
    Other,
}

impl RewardCase {
    /// Index into `EpisodeStats::case_steps` (the declaration order).
    pub fn index(self) -> usize {
        self as usize
    }

    /// Every case, in declaration order.
    pub const ALL: [RewardCase; 4] = [
        RewardCase::Goal,
        RewardCase::Approach,
        RewardCase::Push,
        RewardCase::Other,
    ];

    /// The lower-case name used in trace files and the viewer.
    pub fn name(self) -> &'static str {
        match self {
            RewardCase::Goal => "goal",
            RewardCase::Approach => "approach",
            RewardCase::Push => "push",
            RewardCase::Other => "other",
        }
    }

    /// The case with this [`RewardCase::name`].
    pub fn from_name(name: &str) -> Option<RewardCase> {
        RewardCase::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The geometric facts the reward looks at, before and after one macro step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardInputs {
    /// Box reached the nest during the step.
    pub box_in_goal: bool,
    /// Swarm at the box at the end of the step.
    pub at_box: bool,
    /// dist(swarm, box) before and after.
    pub swarm_box: (f64, f64),
    /// dist(box, goal) before and after.
    pub box_goal: (f64, f64),
    /// (|U|/2)^β at the swarm after the step.
    pub potential: f64,
}

impl TaskConfig {
    /// Equation (7), exactly: the case and its reward.
    pub fn reward(&self, r: &RewardInputs) -> (RewardCase, f64) {
        if r.box_in_goal {
            (RewardCase::Goal, self.reward_goal)
        } else if !r.at_box
            && r.swarm_box.1 < r.swarm_box.0 - self.improve_eps
            && r.potential < self.epsilon
        {
            (RewardCase::Approach, self.reward_approach)
        } else if r.at_box && r.box_goal.1 < r.box_goal.0 - self.improve_eps {
            (RewardCase::Push, self.reward_push)
        } else {
            (RewardCase::Other, self.reward_other)
        }
    }
}

/// The foraging environment: a prepared world (cloned at every reset), the swarm
/// and the episode's bookkeeping.
#[derive(Clone)]
pub struct Foraging {
    /// The task parameters.
    pub task: TaskConfig,
    /// The swarm parameters.
    pub swarm_cfg: SwarmConfig,
    prepared: World,
    /// The live world of the current episode.
    pub world: World,
    /// The live swarm of the current episode.
    pub swarm: Swarm,
    boxes: Vec<BoxId>,
    current: usize,
    steps: usize,
    ret: f64,
    seed: u64,
    physics_per_macro: usize,
    done: bool,
    last_case: Option<RewardCase>,
    case_steps: [usize; 4],
    reached_box: Option<usize>,
    behaviour: Behaviour,
    last_rates: [f64; 3],
    /// Best (swarm–box, box–goal) distances so far for the current box.
    best: (f64, f64),
    /// What `act` measured before its step, for `reward` to compare against.
    pending: Option<Before>,
    /// Physics steps of the current macro step done so far by
    /// [`Foraging::step_robots`] (0 between macro steps).
    robot_ticks: usize,
}

/// The box a step worked on and its distances before the step.
#[derive(Clone, Copy, Debug)]
struct Before {
    /// The box.
    b: BoxId,
    /// dist(swarm, box) the step is scored against (per `TaskConfig::progress`).
    sb0: f64,
    /// dist(box, goal) the step is scored against.
    bg0: f64,
    /// dist(box, goal) right before the step.
    bg_raw0: f64,
}

/// Action size: (v_tras, v_rot, v_sca).
pub const ACT_DIM: usize = 3;
/// Every action entry lies in [−ACT_BOUND, ACT_BOUND]; `step_action` clips to it.
pub const ACT_BOUND: f64 = 1.0;

impl Foraging {
    /// Build the environment; `world`, `swarm` and `task` must be validated.
    pub fn new(
        world: &WorldConfig,
        swarm: &SwarmConfig,
        task: &TaskConfig,
    ) -> Result<Foraging, EnvError> {
        let controller = swarm.controller()?;
        Ok(Foraging::with_controller(world, swarm, task, controller))
    }

    /// Build the environment with an already bound controller.
    pub fn with_controller(
        world: &WorldConfig,
        swarm: &SwarmConfig,
        task: &TaskConfig,
        controller: Controller,
    ) -> Foraging {
        // The U fitted to this swarm and box once; everything below (spawns,
        // limits, the observation's radius scale) uses the fitted values.
        let mut fitted = swarm.clone();
        fitted.formation =
            swarm
                .formation
                .fitted(swarm.robots, world.robot.radius, world.boxes.size);
        let swarm = &fitted;
        let mut prepared = World::new(world);
        let robots: Vec<_> = (0..swarm.robots)
            .map(|_| prepared.add_robot(Pose::new(0.0, 0.0, 0.0)))
            .collect();
        // Boxes start parked outside the arena's interior corner cells; reset places them.
        let boxes: Vec<_> = (0..task.boxes)
            .map(|_| prepared.add_box(Pose::new(0.0, 0.0, 0.0), world.boxes.size, world.boxes.mass))
            .collect();
        let f = &swarm.formation;
        let formation = f.start(Pose::new(0.0, 0.0, 0.0), swarm.robots);
        let swarm_live = Swarm::new(
            robots,
            formation,
            controller,
            swarm.control_hz,
            prepared.dt(),
            &world.lidar,
        )
        .with_unstick(swarm.unstick)
        .with_law(swarm.controller)
        .with_slots(swarm.slots);
        let physics_per_macro = (task.macro_step / prepared.dt()).round().max(1.0) as usize;
        Foraging {
            task: task.clone(),
            swarm_cfg: swarm.clone(),
            world: prepared.clone(),
            prepared,
            swarm: swarm_live,
            boxes,
            current: 0,
            steps: 0,
            ret: 0.0,
            seed: 0,
            physics_per_macro,
            done: false,
            last_case: None,
            case_steps: [0; 4],
            reached_box: None,
            behaviour: Behaviour::default(),
            last_rates: [0.0; 3],
            best: (f64::INFINITY, f64::INFINITY),
            pending: None,
            robot_ticks: 0,
        }
    }

    /// Nest centre (the goal point).
    pub fn goal(&self) -> (f64, f64) {
        self.task.nest.centre()
    }

    /// Where the current box is; the nest centre once every box is home.
    pub fn target_xy(&self) -> (f64, f64) {
        match self.current_box() {
            Some(b) => {
                let p = self.world.box_pose(b);
                (p.x, p.y)
            }
            None => self.goal(),
        }
    }

    /// The length distances are divided by in the observation: the arena's larger side.
    pub fn arena_scale(&self) -> f64 {
        let a = &self.world.config().arena;
        a.width.max(a.height)
    }

    /// Whether box `b`'s centre is inside the nest.
    pub fn box_in_nest(&self, b: BoxId) -> bool {
        let p = self.world.box_pose(b);
        self.task.nest.contains(p.x, p.y)
    }

    /// The box the swarm is working on now.
    pub fn current_box(&self) -> Option<BoxId> {
        self.boxes.get(self.current).copied()
    }

    /// Boxes of the episode in delivery order.
    pub fn boxes(&self) -> &[BoxId] {
        &self.boxes
    }

    /// Macro steps taken in this episode.
    pub fn steps(&self) -> usize {
        self.steps
    }

    /// The reward case of the last step.
    pub fn last_case(&self) -> Option<RewardCase> {
        self.last_case
    }

    /// Physics steps per macro step.
    pub fn physics_per_macro(&self) -> usize {
        self.physics_per_macro
    }

    /// Start an episode: a fresh copy of the prepared world, robots on their slots
    /// in the nest (formation centred on the nest, random heading), boxes uniformly
    /// at random off the walls and outside the nest, not overlapping each other.
    pub fn reset_episode(&mut self, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        self.world = self.prepared.clone();
        self.world.reseed(rng.random::<u64>());
        let cfg = self.world.config().clone();
        let goal = self.goal();
        let heading = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        let f = &self.swarm_cfg.formation;
        self.swarm.formation = f.start(
            Pose {
                x: goal.0,
                y: goal.1,
                theta: heading,
            },
            self.swarm.robots.len(),
        );
        // A robot's centre stays a radius (and 2 cm of play) inside the walls.
        let inset = cfg.robot.radius + 0.02;
        self.swarm.formation.reach = (
            (cfg.arena.width / 2.0 - inset).max(0.0),
            (cfg.arena.height / 2.0 - inset).max(0.0),
        );
        for (i, &r) in self.swarm.robots.iter().enumerate() {
            let (x, y) = self.swarm.formation.target_of(i);
            self.world.set_robot_pose(
                r,
                Pose {
                    x,
                    y,
                    theta: heading,
                },
            );
        }
        let hx = cfg.arena.width / 2.0 - self.task.wall_margin;
        let hy = cfg.arena.height / 2.0 - self.task.wall_margin;
        let min_goal = self.task.nest.radius + self.task.nest_margin;
        let mut placed: Vec<(f64, f64)> = Vec::new();
        for &b in &self.boxes {
            let size = self.world.box_size(b);
            let mut p = (hx.max(0.0), hy.max(0.0));
            // Rejection sampling; bounded so an impossible config cannot hang.
            for _ in 0..10_000 {
                let x = rng.random_range(-hx.max(1e-9)..hx.max(1e-9));
                let y = rng.random_range(-hy.max(1e-9)..hy.max(1e-9));
                let far_goal = (x - goal.0).hypot(y - goal.1) >= min_goal;
                let apart = placed
                    .iter()
                    .all(|&(px, py)| (x - px).hypot(y - py) > 2.0 * size + 0.3);
                if far_goal && apart {
                    p = (x, y);
                    break;
                }
            }
            placed.push(p);
            let theta = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
            self.world.set_box_pose(
                b,
                Pose {
                    x: p.0,
                    y: p.1,
                    theta,
                },
            );
        }
        self.current = 0;
        self.steps = 0;
        self.ret = 0.0;
        self.seed = seed;
        self.done = false;
        self.swarm.reset_clock();
        self.last_case = None;
        self.case_steps = [0; 4];
        self.reached_box = None;
        self.behaviour = Behaviour::default();
        self.last_rates = [0.0; 3];
        self.best = (f64::INFINITY, f64::INFINITY);
        self.pending = None;
        self.robot_ticks = 0;
    }

    /// The observation: every term of [`TERMS`] (`foraging/observation.rs`)
    /// in table order.
    pub fn observe(&self, obs: &mut [f64]) {
        crate::observation::observe(TERMS, self, obs);
    }

    /// Lower and upper bounds of every observation entry (see [`TERMS`]).
    pub fn observation_bounds(&self) -> ([f64; OBS_DIM], [f64; OBS_DIM]) {
        let (mut lo, mut hi) = ([0.0; OBS_DIM], [0.0; OBS_DIM]);
        for ((l, h), t) in lo.iter_mut().zip(hi.iter_mut()).zip(TERMS) {
            (*l, *h) = (t.bounds)(self);
        }
        (lo, hi)
    }

    /// Robot `i`'s own view (the robot-level env): its LiDAR scan (m, beam 0 on
    /// the left) into `scan`, then (distance m, bearing rad) to the current box
    /// and to the nest centre, bearings CCW-positive relative to its heading (the
    /// box reads as the nest once every box is home). Scanning draws LiDAR noise.
    pub fn robot_observation(&mut self, i: usize, scan: &mut [f64]) -> [f64; 4] {
        let r = self.swarm.robots[i];
        self.world.scan(r, scan);
        let pose = self.world.robot_pose(r);
        let goal = self.goal();
        let bxy = self.current_box().map_or(goal, |b| {
            let p = self.world.box_pose(b);
            (p.x, p.y)
        });
        let (db, ab) = range_bearing(pose, bxy);
        let (dn, an) = range_bearing(pose, goal);
        [db, ab, dn, an]
    }

    /// Whether the swarm is at box `b` (see `TaskConfig::at_box_margin`).
    pub fn at_box(&self, b: BoxId) -> bool {
        let c = self.swarm.centroid(&self.world);
        let p = self.world.box_pose(b);
        let reach = self.world.box_size(b) / 2.0
            + self.world.config().robot.radius
            + self.task.at_box_margin;
        (c.0 - p.x).hypot(c.1 - p.y) < reach
    }

    fn distances(&self, b: BoxId) -> (f64, f64) {
        let c = self.swarm.centroid(&self.world);
        let p = self.world.box_pose(b);
        let g = self.goal();
        ((c.0 - p.x).hypot(c.1 - p.y), (g.0 - p.x).hypot(g.1 - p.y))
    }

    /// One macro step with action `a` = (v_tras, v_rot, v_sca) in [−1, 1] (scaled
    /// by the formation limits; values outside are clipped). Returns the reward
    /// and whether the episode is over (all boxes home, or truncated).
    pub fn step_action(&mut self, a: &[f64]) -> (f64, bool, bool) {
        self.step_commanded(a, &[])
    }

    /// [`Foraging::step_action`] with some robots driven directly: robot `i` with
    /// `commands[i] = Some((vtrans m/s, vrot rad/s))` follows that command for the
    /// whole step instead of its fuzzy controller (the robot-level env of the
    /// Python bindings); the rest chase their formation slots as usual.
    pub fn step_commanded(
        &mut self,
        a: &[f64],
        commands: &[Option<(f64, f64)>],
    ) -> (f64, bool, bool) {
        if self.done {
            return (0.0, true, false);
        }
        if self.current_box().is_none() {
            self.done = true;
            return (0.0, true, false);
        }
        self.advance(a, commands);
        let r = self.score();
        let d = Scenario::done(self);
        (r, d.terminated, d.truncated)
    }

    /// The physics of one macro step on the current box (see
    /// [`Foraging::step_commanded`]); what `score` needs is kept in `pending`.
    fn advance(&mut self, a: &[f64], commands: &[Option<(f64, f64)>]) {
        let Some(b) = self.current_box() else {
            return;
        };
        let rates = self.begin_step(b, a);
        self.physics(self.physics_per_macro, rates, commands);
        self.steps += 1;
    }

    /// A macro step's bookkeeping before its physics on box `b` under action
    /// `a` (the distances `score` compares against go to `pending`); returns
    /// the formation's rates.
    fn begin_step(&mut self, b: BoxId, a: &[f64]) -> [f64; 3] {
        let f = &self.swarm_cfg.formation;
        let clip = |v: f64| {
            if v.is_finite() {
                v.clamp(-1.0, 1.0)
            } else {
                0.0
            }
        };
        let rates = [
            clip(a[0]) * f.max_speed,
            clip(a[1]) * f.max_turn_rate,
            clip(a[2]) * f.max_scale_rate,
        ];
        self.last_rates = [clip(a[0]), clip(a[1]), clip(a[2])];
        // "At the limit": within 1 % of ±1, so a squashing (tanh) output layer
        // that saturates counts like a linear one that is clipped.
        if a[..3].iter().any(|v| v.is_nan() || v.abs() >= 0.99) {
            self.behaviour.clipped_steps += 1;
        }
        let (mut sb0, mut bg0) = self.distances(b);
        let bg_raw0 = bg0;
        if self.task.progress == Progress::Best {
            self.best = (self.best.0.min(sb0), self.best.1.min(bg0));
            (sb0, bg0) = self.best;
        }
        let positions = self.swarm.positions(&self.world);
        self.swarm.formation.reassign(&positions);
        self.swarm.set_goal(Some(b), self.goal());
        self.pending = Some(Before {
            b,
            sb0,
            bg0,
            bg_raw0,
        });
        rates
    }

    /// `steps` physics steps of the swarm under the formation's `rates`.
    fn physics(&mut self, steps: usize, rates: [f64; 3], commands: &[Option<(f64, f64)>]) {
        let half = {
            let c = self.world.config();
            (c.arena.width / 2.0, c.arena.height / 2.0)
        };
        let f = &self.swarm_cfg.formation;
        self.swarm
            .run(&mut self.world, steps, rates, f, half, commands);
    }

    /// Control periods a macro step spans, for a learner driving end-to-end
    /// robots one period at a time ([`Foraging::step_robots`]); an error names
    /// the layer or the timing that does not allow it.
    pub fn robot_periods(&self) -> Result<usize, EnvError> {
        if self.swarm.law() != crate::swarm::LowerLayer::EndToEnd {
            return Err(EnvError::Invalid(format!(
                "the robots are driven by swarm.controller = \"{}\": only end-to-end robots \
                 take their wheels from outside",
                self.swarm.law().name()
            )));
        }
        let (every, per) = (self.swarm.control_every(), self.physics_per_macro);
        if !per.is_multiple_of(every) {
            return Err(EnvError::Invalid(format!(
                "a macro step of {per} physics steps is not a whole number of control periods \
                 ({every} physics steps each): change task.macro_step or swarm.control_hz"
            )));
        }
        Ok(per / every)
    }

    /// Start an episode whose end-to-end robots a learner drives from outside
    /// ([`Foraging::step_robots`]): [`Foraging::reset_episode`], then every
    /// robot's first observation into `obs` (rows of the robot observation).
    pub fn reset_robots(&mut self, seed: u64, obs: &mut [f64]) {
        self.reset_episode(seed);
        self.swarm.drive_from_outside();
        self.sense_robots(obs);
    }

    /// One control period of end-to-end robots driven from outside: row i
    /// of `actions` is robot i's (left, right) wheel as a fraction of the
    /// maximum speed, as the end-to-end network outputs them. The macro step is
    /// scored (equation (7)) at its last period, which returns `Some((reward,
    /// terminated, truncated))`; the periods before it return `None`. Then
    /// `obs` gets every robot's next observation. With the same actions this
    /// is the episode an end-to-end policy file runs (the same LiDAR noise
    /// draws in the same order). Check [`Foraging::robot_periods`] first.
    pub fn step_robots(&mut self, actions: &[f64], obs: &mut [f64]) -> Option<(f64, bool, bool)> {
        let out = match self.current_box() {
            Some(b) if !self.done => {
                if self.robot_ticks == 0 {
                    self.begin_step(b, &[0.0; ACT_DIM]);
                }
                self.swarm.drive_robots(&mut self.world, actions);
                let n = self
                    .swarm
                    .control_every()
                    .min(self.physics_per_macro - self.robot_ticks);
                self.physics(n, [0.0; 3], &[]);
                self.robot_ticks += n;
                (self.robot_ticks == self.physics_per_macro).then(|| {
                    self.robot_ticks = 0;
                    self.steps += 1;
                    let r = self.score();
                    let d = Scenario::done(self);
                    (r, d.terminated, d.truncated)
                })
            }
            _ => {
                self.done = true;
                Some((0.0, true, false))
            }
        };
        self.sense_robots(obs);
        out
    }

    /// Every robot's end-to-end observation of the current box (or the nest).
    fn sense_robots(&mut self, obs: &mut [f64]) {
        self.swarm.set_goal(self.current_box(), self.goal());
        self.swarm.sense_robots(&mut self.world, obs);
    }

    /// Equation (7) for the step `advance` simulated, with the episode's
    /// bookkeeping (cases, behaviour, delivery); 0 if nothing was simulated.
    fn score(&mut self) -> f64 {
        let Some(Before {
            b,
            sb0,
            bg0,
            bg_raw0,
        }) = self.pending.take()
        else {
            return 0.0;
        };
        let in_goal = self.box_in_nest(b);
        let (sb1, bg1) = self.distances(b);
        let p = self.world.box_pose(b);
        let offset = self.world.box_size(b) / 2.0 + self.world.config().robot.radius;
        let att = potential::attractor_at(self.task.attractor, (p.x, p.y), self.goal(), offset);
        let pot = potential::magnitude_beta_between(
            self.swarm.centroid(&self.world),
            (p.x, p.y),
            att,
            self.task.beta,
        );
        let inputs = RewardInputs {
            box_in_goal: in_goal,
            at_box: self.at_box(b),
            swarm_box: (sb0, sb1),
            box_goal: (bg0, bg1),
            potential: pot,
        };
        let (case, r) = self.task.reward(&inputs);
        self.last_case = Some(case);
        self.case_steps[case.index()] += 1;
        if self.reached_box.is_none() && self.current == 0 && (inputs.at_box || in_goal) {
            self.reached_box = Some(self.steps);
            let c = self.swarm.centroid(&self.world);
            let g = self.goal();
            let to_goal = (g.1 - p.y).atan2(g.0 - p.x);
            let to_swarm = (c.1 - p.y).atan2(c.0 - p.x);
            self.behaviour.first_touch_deg =
                Some(wrap_angle(to_swarm - to_goal).abs().to_degrees());
        }
        let fp = self.swarm.formation.pose;
        if (p.x - fp.x).hypot(p.y - fp.y) < self.swarm.formation.radius {
            self.behaviour.in_u_steps += 1;
            if bg1 < bg_raw0 - self.task.improve_eps {
                self.behaviour.in_u_homeward_steps += 1;
            }
        }
        if !inputs.box_in_goal
            && !inputs.at_box
            && inputs.swarm_box.1 < inputs.swarm_box.0 - self.task.improve_eps
        {
            self.behaviour.approach_moves += 1;
            if inputs.potential >= self.task.epsilon {
                self.behaviour.withheld_steps += 1;
            }
        }
        self.ret += r;
        if in_goal {
            self.world.remove_box(b);
            self.current += 1;
            self.best = (f64::INFINITY, f64::INFINITY);
        }
        self.done = Scenario::done(self).any();
        r
    }

    /// The statistics of the episode so far.
    pub fn stats(&self) -> EpisodeStats {
        let final_distance = match self.current_box() {
            Some(b) => self.distances(b).1,
            None => 0.0,
        };
        EpisodeStats {
            seed: self.seed,
            success: self.current >= self.boxes.len(),
            delivered: self.current,
            steps: self.steps,
            final_distance,
            ret: self.ret,
            case_steps: self.case_steps,
            reached_box: self.reached_box,
            behaviour: self.behaviour,
            safety: self.swarm.safety(),
        }
    }
}

impl Scenario for Foraging {
    type Config = Config;
    type Info = EpisodeStats;
    type Trace = Trace;

    fn make(cfg: &Config) -> Result<Foraging, EnvError> {
        Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)
    }

    fn terms(&self) -> &'static [ObsTerm<Foraging>] {
        TERMS
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    fn reset(&mut self, seed: u64) {
        self.reset_episode(seed);
    }

    fn act(&mut self, action: &[f64]) {
        if !self.done {
            self.advance(action, &[]);
        }
    }

    fn reward(&mut self) -> f64 {
        self.score()
    }

    /// Every box home (terminated), or the step budget spent first (truncated).
    fn done(&self) -> Done {
        let all_home = self.current >= self.boxes.len();
        Done {
            terminated: all_home,
            truncated: !all_home && self.steps >= self.task.max_steps,
        }
    }

    fn info(&self) -> EpisodeStats {
        self.stats()
    }

    fn set_robot_net(&mut self, net: Option<crate::swarm::RobotNet>) {
        self.swarm.set_robot_net(net);
    }

    fn observe(&self, obs: &mut [f64]) {
        Foraging::observe(self, obs);
    }

    /// [`Foraging::step_action`]: an ended episode steps to (0, done).
    fn step(&mut self, action: &[f64]) -> Step {
        let (reward, done, truncated) = self.step_action(action);
        Step {
            reward,
            done,
            truncated,
        }
    }
}

impl Env for Foraging {
    fn obs_dim(&self) -> usize {
        OBS_DIM
    }

    fn act_dim(&self) -> usize {
        ACT_DIM
    }

    fn reset(&mut self, seed: u64, obs: &mut [f64]) {
        self.reset_episode(seed);
        self.observe(obs);
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Step {
        let Step {
            reward,
            done,
            truncated,
        } = Scenario::step(self, action);
        self.observe(obs);
        Step {
            reward,
            done,
            truncated,
        }
    }
}
