//! The foraging scenario's config: the `[task]` table (episode, placement,
//! reward) and its nest.
use serde::{Deserialize, Serialize};

use super::super::potential::Attractor;
use crate::error::EnvError;
use crate::sim::ArenaConfig;

/// The `[task]` config table: episode, placement and reward parameters. SI units.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskConfig {
    /// Length of one macro (decision) step (s); the paper's 2/3 s.
    pub macro_step: f64,
    /// Truncation: macro steps per episode (the paper's 700).
    pub max_steps: usize,
    /// Boxes per episode, delivered one after another (Figure 8 uses 3).
    pub boxes: usize,
    /// Exponent β applied to the normalised potential |U|/2 (the paper: 1–100, Figure 5 uses 60).
    pub beta: f64,
    /// Threshold ε on (|U|/2)^β above which approaching earns nothing (the paper's 0.2).
    pub epsilon: f64,
    /// "Swarm at the box": the robots' centroid is within box_size/2 + robot radius
    /// + this margin (m) of the box centre.
    pub at_box_margin: f64,
    /// A distance "improves" when it shrinks by more than this over a macro step (m),
    /// so that sensor-free jitter of a resting box earns nothing.
    pub improve_eps: f64,
    /// Boxes are placed at least this far (m) from the walls, so the swarm can get behind them.
    pub wall_margin: f64,
    /// Boxes are placed at least this far (m) outside the nest's edge.
    pub nest_margin: f64,
    /// What "improves dist(·,·)" of equation (7) compares against: `best` = the
    /// best (smallest) distance so far in the episode (for the current box), so
    /// moving back and forth earns nothing; `step` = the distance one macro step
    /// earlier (the literal reading, which oscillation can farm).
    pub progress: Progress,
    /// What the observation's "formation rotation" is: `rate` = the rotation rate
    /// applied in the last macro step (normalised to [−1, 1]; keeps the
    /// observation invariant under rotating the whole scene), or `heading` = the
    /// formation heading in the world frame divided by π.
    pub rotation_obs: RotationObs,
    /// Where equation (8)'s attractive charge sits: `behind` the box (the paper,
    /// literally) or at the `goal` (the paper's stated purpose; see DESIGN-DECISIONS.md).
    pub attractor: Attractor,
    /// Reward when a box reaches the nest.
    pub reward_goal: f64,
    /// Reward for approaching the box (not yet at it, potential below ε).
    pub reward_approach: f64,
    /// Reward for pushing the box closer to the goal while at it.
    pub reward_push: f64,
    /// Reward in every other case.
    pub reward_other: f64,
    /// The nest: where the robots start and the boxes go (`[task.nest]`; old
    /// files' `[world.nest]` is read as this, see `crate::config`).
    pub nest: NestConfig,
}

impl Default for TaskConfig {
    fn default() -> Self {
        TaskConfig {
            macro_step: 2.0 / 3.0,
            max_steps: 700,
            boxes: 1,
            beta: 60.0,
            epsilon: 0.2,
            at_box_margin: 0.25,
            improve_eps: 0.002,
            wall_margin: 0.6,
            nest_margin: 0.6,
            progress: Progress::Best,
            rotation_obs: RotationObs::Rate,
            attractor: Attractor::Behind,
            reward_goal: 100.0,
            reward_approach: 1.0,
            reward_push: 5.0,
            reward_other: -1.0,
            nest: NestConfig::default(),
        }
    }
}

impl TaskConfig {
    /// Check ranges; errors name the field.
    pub fn validate(&self) -> Result<(), EnvError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(EnvError::Invalid(format!(
                    "task.{name} = {v}: expected a finite value > 0"
                )))
            }
        };
        let nonneg = |name: &str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(EnvError::Invalid(format!(
                    "task.{name} = {v}: expected a finite value ≥ 0"
                )))
            }
        };
        pos("macro_step", self.macro_step)?;
        pos("beta", self.beta)?;
        nonneg("epsilon", self.epsilon)?;
        nonneg("at_box_margin", self.at_box_margin)?;
        nonneg("improve_eps", self.improve_eps)?;
        nonneg("wall_margin", self.wall_margin)?;
        nonneg("nest_margin", self.nest_margin)?;
        for (n, v) in [
            ("reward_goal", self.reward_goal),
            ("reward_approach", self.reward_approach),
            ("reward_push", self.reward_push),
            ("reward_other", self.reward_other),
        ] {
            if !v.is_finite() {
                return Err(EnvError::Invalid(format!(
                    "task.{n} = {v}: expected a finite number"
                )));
            }
        }
        if self.max_steps == 0 {
            return Err(EnvError::Invalid(
                "task.max_steps = 0: expected at least 1 macro step".to_string(),
            ));
        }
        if self.boxes == 0 || self.boxes > 32 {
            return Err(EnvError::Invalid(format!(
                "task.boxes = {}: expected 1 to 32",
                self.boxes
            )));
        }
        Ok(())
    }
}

/// The reference distance of "improves" (see `TaskConfig::progress`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Progress {
    /// Best distance so far in the episode.
    Best,
    /// Distance one macro step earlier.
    Step,
}

/// The observation's formation-rotation entry (see `TaskConfig::rotation_obs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RotationObs {
    /// Last applied rotation rate / max rate.
    Rate,
    /// World-frame heading / π.
    Heading,
}

/// The nest (goal zone): a circle on the floor, no collider; the robots start
/// in it and a box is delivered when its centre is inside.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NestConfig {
    /// Centre x (m). The paper does not place it; default: the arena centre.
    pub x: f64,
    /// Centre y (m). Default: the arena centre.
    pub y: f64,
    /// Radius (m). Default 0.4 m: room for 3 robots to start in it; a box is
    /// delivered when its centre is inside.
    pub radius: f64,
}

impl Default for NestConfig {
    fn default() -> Self {
        NestConfig {
            x: 0.0,
            y: 0.0,
            radius: 0.4,
        }
    }
}

impl NestConfig {
    /// The centre (the goal point).
    pub fn centre(&self) -> (f64, f64) {
        (self.x, self.y)
    }

    /// Whether the point `(x, y)` is inside the circle (edge included).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        (x - self.x).hypot(y - self.y) <= self.radius
    }

    /// Check the nest against `arena`; errors name the field (`task.nest.x`).
    pub fn validate(&self, arena: &ArenaConfig) -> Result<(), EnvError> {
        if !(self.radius.is_finite() && self.radius > 0.0) {
            return Err(EnvError::Invalid(format!(
                "task.nest.radius = {}: must be a length > 0 m",
                self.radius
            )));
        }
        let (hx, hy) = (arena.width / 2.0, arena.height / 2.0);
        for (name, v, h) in [("x", self.x, hx), ("y", self.y, hy)] {
            if !(v.is_finite() && v.abs() + self.radius <= h) {
                return Err(EnvError::Invalid(format!(
                    "task.nest.{name} = {v}: the nest circle must lie inside the arena: |{name}| + radius ≤ {h} m"
                )));
            }
        }
        Ok(())
    }
}
