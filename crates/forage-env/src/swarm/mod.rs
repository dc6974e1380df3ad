//! The swarm: microscopic fuzzy controllers bound to robots, and the U formation
//! whose slots they chase.
use serde::{Deserialize, Serialize};

pub mod controller;
pub mod end_to_end;
pub mod formation;
pub mod occlusion;
pub mod safety;
pub mod zones;

pub use controller::{go_to_point, Controller, LowerLayer};
pub use end_to_end::{
    robot_obs_dim, wheel_speeds, RobotDrive, RobotNet, RobotScale, RobotSense, ROBOT_ACT_DIM,
};
pub use formation::{wrap_angle, Formation, FormationConfig, Targets};
pub use occlusion::{occlusion_slot, SlotRule};
pub use safety::{Safety, SafetySummary, SafetyWatch};
pub use zones::{zones, Zones};

use crate::error::EnvError;
use crate::sim::{BoxId, Pose, RobotId, World};

/// The `[swarm]` config table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwarmConfig {
    /// Number of robots.
    pub robots: usize,
    /// Rule base file (FLL); empty = the shipped `rules/paper.fll`.
    pub rules: String,
    /// What drives each robot to its slot: the fuzzy rules (the paper's) or a
    /// plain go-to-point law.
    pub controller: LowerLayer,
    /// Where each robot's slot comes from: the U formation (the paper's) or
    /// the occlusion rule (`swarm/occlusion.rs`). Left out of written configs
    /// when it is the paper's, so their bytes stay as they were.
    #[serde(skip_serializing_if = "SlotRule::is_formation")]
    pub slots: SlotRule,
    /// Rate of LiDAR sensing + fuzzy control (Hz); rounded to a whole number of physics steps.
    pub control_hz: f64,
    /// The formation's shape and limits.
    pub formation: FormationConfig,
    /// Backing out of deadlocks (`[swarm.unstick]`).
    pub unstick: Unstick,
}

/// `[swarm.unstick]`: a robot whose controller asks it to drive but that has
/// not moved for `after` seconds (pressed head-on against another robot or a
/// wall: the paper's rules never reverse, and "front is emer → vtrans is
/// medium" keeps both wheels pushing, so such a jam lasts for ever) reverses at
/// `speed` for `backoff` seconds, turning toward its slot. Not in the paper
/// (docs/DESIGN-DECISIONS.md, "Deadlocks").
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Unstick {
    /// Seconds without moving (2 cm, 0.15 rad) before backing out; 0 = never.
    pub after: f64,
    /// Seconds of reversing.
    pub backoff: f64,
    /// Reverse speed (m/s).
    pub speed: f64,
}

impl Default for Unstick {
    fn default() -> Self {
        Unstick {
            after: 3.0,
            backoff: 1.0,
            speed: 0.1,
        }
    }
}

impl Unstick {
    /// Off: the paper's behaviour.
    pub const OFF: Unstick = Unstick {
        after: 0.0,
        backoff: 0.0,
        speed: 0.0,
    };

    fn validate(&self) -> Result<(), EnvError> {
        let f = |name: &str, v: f64, ok: bool, what: &str| {
            if v.is_finite() && ok {
                Ok(())
            } else {
                Err(EnvError::Invalid(format!(
                    "swarm.unstick.{name} = {v}: expected {what}"
                )))
            }
        };
        f(
            "after",
            self.after,
            self.after >= 0.0,
            "seconds >= 0 (0 = off)",
        )?;
        f("backoff", self.backoff, self.backoff >= 0.0, "seconds >= 0")?;
        f(
            "speed",
            self.speed,
            (0.0..=1.0).contains(&self.speed),
            "0 to 1 m/s",
        )
    }
}

/// One robot's watch for a jam: where it was when the watch began, for how
/// many control periods, and how many periods of reversing are left.
#[derive(Clone, Copy, Debug)]
struct Jam {
    anchor: Pose,
    periods: usize,
    backoff: usize,
}

impl Default for Jam {
    fn default() -> Self {
        Jam {
            anchor: Pose::new(0.0, 0.0, 0.0),
            periods: 0,
            backoff: 0,
        }
    }
}

/// The largest swarm a config may ask for. Memory is linear in the swarm
/// (a few kB a robot on either engine), so this is no memory bound: it keeps
/// an accidental 10⁶ from starting a run that would take days, and keeps body
/// ids well inside the fast engine's contact keys (< 2¹⁵).
pub const MAX_ROBOTS: usize = 1000;

impl Default for SwarmConfig {
    fn default() -> Self {
        SwarmConfig {
            robots: 3,
            rules: String::new(),
            controller: LowerLayer::Fuzzy,
            slots: SlotRule::Formation,
            control_hz: 15.0,
            formation: FormationConfig::default(),
            unstick: Unstick::default(),
        }
    }
}

impl SwarmConfig {
    /// Check ranges; errors name the field.
    pub fn validate(&self) -> Result<(), EnvError> {
        if self.robots == 0 || self.robots > MAX_ROBOTS {
            return Err(EnvError::Invalid(format!(
                "swarm.robots = {}: expected 1 to {MAX_ROBOTS} robots",
                self.robots
            )));
        }
        if !(self.control_hz.is_finite() && self.control_hz > 0.0) {
            return Err(EnvError::Invalid(format!(
                "swarm.control_hz = {}: expected a rate > 0 Hz",
                self.control_hz
            )));
        }
        if self.slots == SlotRule::Occlusion && self.controller == LowerLayer::EndToEnd {
            return Err(EnvError::Invalid(
                "swarm.slots = \"occlusion\" with swarm.controller = \"end-to-end\": end-to-end \
                 robots follow no slot (use fuzzy or go-to-point)"
                    .into(),
            ));
        }
        self.unstick.validate()?;
        self.formation.validate()
    }

    /// Whether the robots follow the U (not end-to-end, slots from the formation).
    pub fn follows_formation(&self) -> bool {
        self.controller != LowerLayer::EndToEnd && self.slots.is_formation()
    }

    /// Load and bind the configured rule base.
    pub fn controller(&self) -> Result<Controller, EnvError> {
        if self.rules.is_empty() {
            return Ok(Controller::paper());
        }
        let text = std::fs::read_to_string(&self.rules).map_err(|error| EnvError::Read {
            what: "swarm.rules: cannot read".into(),
            path: self.rules.clone(),
            error,
        })?;
        Controller::from_fll(&text, &self.rules)
    }
}

/// Distance (m) and bearing (rad, CCW-positive, relative to the heading) from a pose to a point.
pub fn range_bearing(from: Pose, to: (f64, f64)) -> (f64, f64) {
    let dx = to.0 - from.x;
    let dy = to.1 - from.y;
    (
        (dx * dx + dy * dy).sqrt(),
        wrap_angle(dy.atan2(dx) - from.theta),
    )
}

/// What end-to-end robot `r` senses of `target` and `nest` (world
/// coordinates) from where it is, and its wheels.
fn robot_sense(world: &World, r: RobotId, target: (f64, f64), nest: (f64, f64)) -> RobotSense {
    let pose = world.robot_pose(r);
    RobotSense {
        to_box: range_bearing(pose, target),
        to_nest: range_bearing(pose, nest),
        wheels: world.wheel_speeds(r),
    }
}

/// `out` = the robots' positions, in order (a buffer the caller keeps).
fn fill_positions(robots: &[RobotId], world: &World, out: &mut Vec<(f64, f64)>) {
    out.clear();
    out.extend(robots.iter().map(|&r| {
        let p = world.robot_pose(r);
        (p.x, p.y)
    }));
}

/// Robots of one world driven by one rule base toward their formation slots.
#[derive(Clone, Debug)]
pub struct Swarm {
    /// The robots, in the order the formation indexes them.
    pub robots: Vec<RobotId>,
    /// The virtual formation.
    pub formation: Formation,
    controller: Controller,
    law: LowerLayer,
    slots: SlotRule,
    /// The last LiDAR scan of every robot, robot after robot (`beams` values each).
    scans: Vec<f64>,
    beams: usize,
    /// Which beams form the controller's three zones (the platform's).
    zones: crate::sim::LidarZones,
    control_every: usize,
    dt: f64,
    tick: usize,
    unstick: Unstick,
    jams: Vec<Jam>,
    /// The formation's targets, shared by `advance` and `control` within a
    /// control period and kept to the next while the formation stays put.
    targets: Targets,
    /// Robot positions of the current control period (a buffer, not state).
    pos: Vec<(f64, f64)>,
    /// The occlusion rule's slots of the current control period (a buffer).
    own: Vec<(f64, f64)>,
    /// The episode's contacts and near-obstacle speeds, sampled every control period.
    safety: SafetyWatch,
    /// What drives end-to-end robots.
    drive: RobotDrive,
    /// What end-to-end robots sense: the current box (none: all home) and the nest.
    goal: (Option<BoxId>, (f64, f64)),
}

impl Swarm {
    /// Bind `robots` (already in `world`) to a controller and a formation;
    /// `physics_dt` fixes how many physics steps one control period spans, and
    /// `lidar` (the world's) how many beams a robot scans and which form its zones.
    pub fn new(
        robots: Vec<RobotId>,
        formation: Formation,
        controller: Controller,
        control_hz: f64,
        physics_dt: f64,
        lidar: &crate::sim::LidarConfig,
    ) -> Swarm {
        let beams = lidar.angles_deg.len();
        let control_every = ((1.0 / control_hz) / physics_dt).round().max(1.0) as usize;
        let n = robots.len();
        Swarm {
            scans: vec![0.0; beams * robots.len()],
            beams,
            zones: lidar.zones,
            robots,
            formation,
            controller,
            law: LowerLayer::Fuzzy,
            slots: SlotRule::Formation,
            control_every,
            dt: physics_dt,
            tick: 0,
            unstick: Unstick::OFF,
            jams: vec![Jam::default(); n],
            targets: Targets::new(),
            pos: Vec::with_capacity(n),
            own: Vec::with_capacity(n),
            safety: SafetyWatch::default(),
            drive: RobotDrive::Still,
            goal: (None, (0.0, 0.0)),
        }
    }

    /// The same swarm, backing out of jams as `unstick` says (off by default).
    pub fn with_unstick(mut self, unstick: Unstick) -> Swarm {
        self.unstick = unstick;
        self
    }

    /// The same swarm, its robots driven to their slots by `law`.
    pub fn with_law(mut self, law: LowerLayer) -> Swarm {
        self.law = law;
        self
    }

    /// The same swarm, its slots from `slots`.
    pub fn with_slots(mut self, slots: SlotRule) -> Swarm {
        self.slots = slots;
        self
    }

    /// The lower layer driving the robots.
    pub fn law(&self) -> LowerLayer {
        self.law
    }

    /// Give end-to-end robots their shared network (the policy under
    /// evaluation); none: they stand.
    pub fn set_robot_net(&mut self, net: Option<RobotNet>) {
        self.drive = net.map_or(RobotDrive::Still, RobotDrive::Net);
    }

    /// Drive end-to-end robots from outside (a learner acting for every
    /// robot): each control period leaves their wheels as the last
    /// [`Swarm::drive_robots`] set them, and [`Swarm::sense_robots`] scans.
    pub fn drive_from_outside(&mut self) {
        self.drive = RobotDrive::Outside;
    }

    /// What end-to-end robots aim at this control period (the current box, or
    /// the nest once all are home), the nest, and the scales of their senses.
    fn aim(&self, world: &World) -> ((f64, f64), (f64, f64), RobotScale) {
        let nest = self.goal.1;
        let target = self.goal.0.map_or(nest, |b| {
            let p = world.box_pose(b);
            (p.x, p.y)
        });
        (target, nest, RobotScale::of(world))
    }

    /// Every robot's end-to-end observation, row by row (its LiDAR scan, drawn
    /// now with its noise, and its senses; before any normalisation): what a
    /// learner acting from outside sees before it drives.
    pub fn sense_robots(&mut self, world: &mut World, obs: &mut [f64]) {
        let (target, nest, k) = self.aim(world);
        let width = robot_obs_dim(self.beams);
        for (i, row) in obs.chunks_mut(width).enumerate().take(self.robots.len()) {
            let scan = &mut self.scans[i * self.beams..(i + 1) * self.beams];
            world.scan(self.robots[i], scan);
            let sense = robot_sense(world, self.robots[i], target, nest);
            RobotNet::observation(scan, &sense, &k, row);
        }
    }

    /// Set every robot's wheels from `actions` (row i: robot i's left and
    /// right wheel as fractions of the maximum speed, clipped to [−1, 1] as the
    /// robot network's outputs are).
    pub fn drive_robots(&mut self, world: &mut World, actions: &[f64]) {
        let k = RobotScale::of(world);
        for (&r, a) in self.robots.iter().zip(actions.chunks(ROBOT_ACT_DIM)) {
            let (vl, vr) = wheel_speeds([a[0], a[1]], &k);
            world.set_wheel_speeds(r, vl, vr);
        }
    }

    /// Where end-to-end robots sense the box (none once every box is home: they
    /// sense the nest instead) and the nest centre.
    pub fn set_goal(&mut self, current_box: Option<BoxId>, nest: (f64, f64)) {
        self.goal = (current_box, nest);
    }

    /// Physics steps per control period (sensing + fuzzy control).
    pub fn control_every(&self) -> usize {
        self.control_every
    }

    /// Robot positions in formation order.
    pub fn positions(&self, world: &World) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(self.robots.len());
        fill_positions(&self.robots, world, &mut out);
        out
    }

    /// Centroid of the robots.
    pub fn centroid(&self, world: &World) -> (f64, f64) {
        let n = self.robots.len().max(1) as f64;
        self.positions(world)
            .iter()
            .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n))
    }

    /// Sense and command every robot once: LiDAR zones + its slot's distance and
    /// bearing → fuzzy engine → (vtrans, vrot) → wheels. A robot with an entry
    /// `Some((vtrans, vrot))` in `commands` is driven by that instead (and does
    /// not scan); robots past the end of `commands` run their controller.
    pub fn control(&mut self, world: &mut World, commands: &[Option<(f64, f64)>]) {
        let end_to_end = self.law == LowerLayer::EndToEnd;
        if end_to_end && matches!(self.drive, RobotDrive::Outside) {
            // Their wheels are the learner's (`drive_robots`).
            return;
        }
        // Taken out for the loop, which needs `self` for the jam watch.
        let mut targets = std::mem::take(&mut self.targets);
        let mut own = std::mem::take(&mut self.own);
        let t = match self.slots {
            SlotRule::Formation => targets.of(&self.formation),
            SlotRule::Occlusion => {
                self.occlusion_slots(world, &mut own);
                &own
            }
        };
        // What end-to-end robots aim at and how they scale it: the same for
        // every robot of this control period.
        let aim = end_to_end.then(|| self.aim(world));
        // A range over the robots, not over `t`: robots driven by `commands`
        // need no target, and the loop body borrows `self`.
        #[allow(clippy::needless_range_loop)]
        for i in 0..self.robots.len() {
            let r = self.robots[i];
            if let Some(&Some((vt, vr))) = commands.get(i) {
                world.set_command(r, vt, vr);
                continue;
            }
            let scan = &mut self.scans[i * self.beams..(i + 1) * self.beams];
            world.scan(r, scan);
            let pose = world.robot_pose(r);
            if let Some((target, nest, k)) = aim {
                let (vl, vr) = match &mut self.drive {
                    RobotDrive::Net(net) => {
                        net.wheels(scan, &robot_sense(world, r, target, nest), &k)
                    }
                    _ => (0.0, 0.0),
                };
                world.set_wheel_speeds(r, vl, vr);
                continue;
            }
            let z = zones(scan, &self.zones);
            let (dist, ang) = range_bearing(pose, t[i]);
            let (vt, vr) = if self.law == LowerLayer::Fuzzy {
                self.controller.command(z, dist, ang)
            } else {
                go_to_point(dist, ang)
            };
            let (vt, vr) = self.unjam(i, pose, vt, vr, ang);
            world.set_command(r, vt, vr);
        }
        self.targets = targets;
        self.own = own;
    }

    /// `out` = every robot's slot by the occlusion rule, toward the nest
    /// behind the current box (none: each robot stays where it is).
    fn occlusion_slots(&self, world: &World, out: &mut Vec<(f64, f64)>) {
        fill_positions(&self.robots, world, out);
        if let (Some(b), nest) = self.goal {
            let (pose, c) = (world.box_pose(b), world.config());
            for p in out.iter_mut() {
                *p = occlusion_slot(*p, c.robot.radius, pose, c.boxes.size, nest);
            }
        }
    }

    /// Robot `i`'s command after the jam watch: the controller's own, or
    /// reversing while turning its front toward the slot (bearing `ang`).
    fn unjam(&mut self, i: usize, pose: Pose, vt: f64, vr: f64, ang: f64) -> (f64, f64) {
        let u = self.unstick;
        if u.after <= 0.0 {
            return (vt, vr);
        }
        let period = self.control_every as f64 * self.dt;
        let jam = &mut self.jams[i];
        if jam.backoff > 0 {
            jam.backoff -= 1;
            jam.anchor = pose;
            jam.periods = 0;
            // Reversing with ω of the bearing's sign swings the front toward it.
            return (-u.speed, 1.0f64.copysign(ang));
        }
        let moved = (pose.x - jam.anchor.x).hypot(pose.y - jam.anchor.y) > 0.02
            || wrap_angle(pose.theta - jam.anchor.theta).abs() > 0.15;
        if moved || vt < 0.02 || jam.periods == 0 {
            jam.anchor = pose;
            jam.periods = 1;
            return (vt, vr);
        }
        jam.periods += 1;
        if jam.periods as f64 * period >= u.after {
            jam.backoff = (u.backoff / period).round() as usize;
            jam.periods = 0;
        }
        (vt, vr)
    }

    /// Advance the world by `physics_steps` physics steps under the formation
    /// rates (v_tras, v_rot, v_sca). At every control period the formation moves
    /// by its rates over that period (so slots glide rather than jump once per
    /// macro step) and every robot senses and is commanded once (see
    /// [`Swarm::control`] for `commands`; empty = every robot fuzzy).
    pub fn run(
        &mut self,
        world: &mut World,
        physics_steps: usize,
        rates: [f64; 3],
        cfg: &FormationConfig,
        half_extent: (f64, f64),
        commands: &[Option<(f64, f64)>],
    ) {
        let period = self.control_every as f64 * world.dt();
        for _ in 0..physics_steps {
            if self.tick.is_multiple_of(self.control_every) {
                fill_positions(&self.robots, world, &mut self.pos);
                self.formation.advance_with(
                    rates,
                    period,
                    cfg,
                    &self.pos,
                    half_extent,
                    &mut self.targets,
                );
                self.control(world, commands);
            }
            self.tick += 1;
            world.step();
            if self.tick.is_multiple_of(self.control_every) {
                self.safety.sample(world, &self.robots, period);
            }
        }
    }

    /// Robot `i`'s last LiDAR scan (m per beam, as its controller read it; zeros
    /// before the first control period of the swarm's life).
    pub fn last_scan(&self, i: usize) -> &[f64] {
        &self.scans[i * self.beams..(i + 1) * self.beams]
    }

    /// The safety measures since the last [`Swarm::reset_clock`].
    pub fn safety(&self) -> Safety {
        self.safety.totals()
    }

    /// Reset the control phase and the safety measures (at episode start).
    pub fn reset_clock(&mut self) {
        self.tick = 0;
        self.jams.fill(Jam::default());
        self.safety.reset();
    }
}
