//! The swarm: microscopic fuzzy controllers bound to robots, and the U formation
//! whose slots they chase.
use serde::{Deserialize, Serialize};

pub mod controller;
pub mod formation;
pub mod zones;

pub use controller::Controller;
pub use formation::{wrap_angle, Formation, FormationConfig};
pub use zones::{zones, Zones};

use crate::error::EnvError;
use crate::sim::{Pose, RobotId, World};

/// The `[swarm]` config table.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SwarmConfig {
    /// Number of robots.
    pub robots: usize,
    /// Rule base file (FLL); empty = the shipped `rules/paper.fll`.
    pub rules: String,
    /// Rate of LiDAR sensing + fuzzy control (Hz); rounded to a whole number of physics steps.
    pub control_hz: f64,
    /// The formation's shape and limits.
    pub formation: FormationConfig,
}

impl Default for SwarmConfig {
    fn default() -> Self {
        SwarmConfig {
            robots: 3,
            rules: String::new(),
            control_hz: 15.0,
            formation: FormationConfig::default(),
        }
    }
}

impl SwarmConfig {
    /// Check ranges; errors name the field.
    pub fn validate(&self) -> Result<(), EnvError> {
        if self.robots == 0 || self.robots > 64 {
            return Err(EnvError::Invalid(format!(
                "swarm.robots = {}: expected 1 to 64 robots",
                self.robots
            )));
        }
        if !(self.control_hz.is_finite() && self.control_hz > 0.0) {
            return Err(EnvError::Invalid(format!(
                "swarm.control_hz = {}: expected a rate > 0 Hz",
                self.control_hz
            )));
        }
        self.formation.validate()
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

/// Robots of one world driven by one rule base toward their formation slots.
#[derive(Clone, Debug)]
pub struct Swarm {
    /// The robots, in the order the formation indexes them.
    pub robots: Vec<RobotId>,
    /// The virtual formation.
    pub formation: Formation,
    controller: Controller,
    /// The last LiDAR scan of every robot, robot after robot (`beams` values each).
    scans: Vec<f64>,
    beams: usize,
    control_every: usize,
    tick: usize,
}

impl Swarm {
    /// Bind `robots` (already in `world`) to a controller and a formation;
    /// `physics_dt` fixes how many physics steps one control period spans.
    pub fn new(
        robots: Vec<RobotId>,
        formation: Formation,
        controller: Controller,
        control_hz: f64,
        physics_dt: f64,
        beams: usize,
    ) -> Swarm {
        let control_every = ((1.0 / control_hz) / physics_dt).round().max(1.0) as usize;
        Swarm {
            scans: vec![0.0; beams * robots.len()],
            beams,
            robots,
            formation,
            controller,
            control_every,
            tick: 0,
        }
    }

    /// Physics steps per control period (sensing + fuzzy control).
    pub fn control_every(&self) -> usize {
        self.control_every
    }

    /// Robot positions in formation order.
    pub fn positions(&self, world: &World) -> Vec<(f64, f64)> {
        self.robots
            .iter()
            .map(|&r| {
                let p = world.robot_pose(r);
                (p.x, p.y)
            })
            .collect()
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
        for (i, &r) in self.robots.iter().enumerate() {
            if let Some(&Some((vt, vr))) = commands.get(i) {
                world.set_command(r, vt, vr);
                continue;
            }
            let scan = &mut self.scans[i * self.beams..(i + 1) * self.beams];
            world.scan(r, scan);
            let z = zones(scan);
            let (dist, ang) = range_bearing(world.robot_pose(r), self.formation.target_of(i));
            let (vt, vr) = self.controller.command(z, dist, ang);
            world.set_command(r, vt, vr);
        }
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
                let pos = self.positions(world);
                self.formation
                    .advance(rates, period, cfg, &pos, half_extent);
                self.control(world, commands);
            }
            self.tick += 1;
            world.step();
        }
    }

    /// Robot `i`'s last LiDAR scan (m per beam, as its controller read it; zeros
    /// before the first control period of the swarm's life).
    pub fn last_scan(&self, i: usize) -> &[f64] {
        &self.scans[i * self.beams..(i + 1) * self.beams]
    }

    /// Reset the control phase (at episode start).
    pub fn reset_clock(&mut self) {
        self.tick = 0;
    }
}
