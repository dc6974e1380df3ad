//! The scenario config: one TOML file with the tables `[world]` (physics),
//! `[swarm]` (robots, rules, formation) and `[task]` (episode and reward).
//! Every key has the paper's value as its default; unknown keys, wrong types and
//! impossible values are errors that name the file and the field.
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{EnvError, Result};
use crate::sim::WorldConfig;
use crate::swarm::SwarmConfig;
use crate::task::TaskConfig;

/// The whole scenario.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    /// Physical world: arena, robots, LiDAR, boxes, nest, physics, noise.
    pub world: WorldConfig,
    /// The swarm: number of robots, rule base, control rate, formation.
    pub swarm: SwarmConfig,
    /// The foraging task: episode length, reward, placement.
    pub task: TaskConfig,
}

impl Config {
    /// Parse TOML text; `origin` (the file's path) prefixes every error, and a
    /// platform file named in `[world]` is read relative to its directory.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Config> {
        let mut cfg: Config = toml::from_str(text).map_err(|error| EnvError::Toml {
            origin: origin.to_string(),
            error,
        })?;
        // `[world] platform = "..."`: read by the sim crate's one platform loader,
        // relative to `origin`'s directory; its errors name both files.
        cfg.world.resolve_platform(text, origin)?;
        cfg.validate().map_err(|e| e.context(origin))?;
        Ok(cfg)
    }

    /// Parse the same tables written as JSON (e.g. a Python dict); `origin`
    /// prefixes every error.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Config> {
        let cfg: Config = serde_json::from_str(text).map_err(|error| EnvError::Json {
            origin: origin.to_string(),
            error,
        })?;
        cfg.validate().map_err(|e| e.context(origin))?;
        Ok(cfg)
    }

    /// Read and parse a TOML file.
    pub fn load(path: &Path) -> Result<Config> {
        let text = std::fs::read_to_string(path).map_err(|error| EnvError::Read {
            what: "cannot read config".into(),
            path: path.display().to_string(),
            error,
        })?;
        Config::from_toml_str(&text, &path.display().to_string())
    }

    /// The file at `path`, or the defaults (= `configs/paper.toml`) when `None`.
    pub fn load_or_default(path: Option<&Path>) -> Result<Config> {
        match path {
            Some(p) => Config::load(p),
            None => Ok(Config::default()),
        }
    }

    /// Check every table; the message names the field (e.g. `world.boxes.mass`).
    pub fn validate(&self) -> Result<()> {
        self.world.validate()?;
        self.swarm.validate()?;
        self.task.validate()?;
        let w = &self.world;
        let need = 2.0 * self.task.wall_margin;
        if need >= w.arena.width || need >= w.arena.height {
            return Err(EnvError::Invalid(format!(
                "task.wall_margin = {}: leaves no room for a box in a {} × {} m arena",
                self.task.wall_margin, w.arena.width, w.arena.height
            )));
        }
        Ok(())
    }

    /// The config as TOML text (what a run folder stores).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a Config always serialises")
    }
}
