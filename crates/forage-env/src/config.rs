//! The scenario config: one TOML file with the tables `[world]` (physics),
//! `[swarm]` (robots, rules, formation) and `[task]` (episode, reward, nest).
//! Every key has the paper's value as its default; unknown keys, wrong types and
//! impossible values are errors that name the file and the field.
//!
//! The nest belongs to the task (`[task.nest]`); files written before it moved
//! hold it as `[world.nest]`, which is read as `[task.nest]` (both at once is an
//! error naming the two).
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
    /// Physical world: arena, robots, LiDAR, boxes, physics, noise.
    pub world: WorldConfig,
    /// The swarm: number of robots, rule base, control rate, formation.
    pub swarm: SwarmConfig,
    /// The foraging task: episode length, reward, placement, nest.
    pub task: TaskConfig,
}

impl Config {
    /// Parse TOML text; `origin` (the file's path) prefixes every error, and a
    /// platform file named in `[world]` is read relative to its directory.
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Config> {
        let toml_err = |error| EnvError::Toml {
            origin: origin.to_string(),
            error,
        };
        // Only a file with the old `[world.nest]` is re-encoded (its errors then
        // lose their line numbers); every other file parses as written.
        let mut cfg: Config = match legacy_nest_toml(text).map_err(|e| e.context(origin))? {
            Some(moved) => toml::from_str(&moved).map_err(toml_err)?,
            None => toml::from_str(text).map_err(toml_err)?,
        };
        // `[world] platform = "..."`: read by the sim crate's one platform loader,
        // relative to `origin`'s directory; its errors name both files.
        cfg.world.resolve_platform(text, origin)?;
        cfg.validate().map_err(|e| e.context(origin))?;
        Ok(cfg)
    }

    /// Parse the same tables written as JSON (e.g. a Python dict); `origin`
    /// prefixes every error.
    pub fn from_json_str(text: &str, origin: &str) -> Result<Config> {
        let json_err = |error| EnvError::Json {
            origin: origin.to_string(),
            error,
        };
        let cfg: Config = match legacy_nest_json(text).map_err(|e| e.context(origin))? {
            Some(moved) => serde_json::from_value(moved).map_err(json_err)?,
            None => serde_json::from_str(text).map_err(json_err)?,
        };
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
        self.task.nest.validate(&w.arena)?;
        let need = 2.0 * self.task.wall_margin;
        if need >= w.arena.width || need >= w.arena.height {
            return Err(EnvError::Invalid(format!(
                "task.wall_margin = {}: leaves no room for a box in a {} × {} m arena",
                self.task.wall_margin, w.arena.width, w.arena.height
            )));
        }
        self.swarm_fits()
    }

    /// Whether the swarm and the box fit the arena: the robots cover at most
    /// half of it, the (fitted) U they start in fits inside the walls, and a box
    /// placed `task.wall_margin` from a wall stays clear of it.
    fn swarm_fits(&self) -> Result<()> {
        let w = &self.world;
        let (aw, ah) = (w.arena.width, w.arena.height);
        let (n, r) = (self.swarm.robots, w.robot.radius);
        let cover = n as f64 * std::f64::consts::PI * r * r;
        if cover > 0.5 * aw * ah {
            return Err(EnvError::Invalid(format!(
                "swarm.robots = {n}: {n} robots of radius {r} m cover {cover:.1} m², more than \
                 half of the {aw} × {ah} m arena ({:.1} m²); use fewer robots or a larger \
                 world.arena",
                0.5 * aw * ah
            )));
        }
        let f = self.swarm.formation.fitted(n, r, w.boxes.size);
        let room = 0.5 * aw.min(ah) - r;
        let reach = f.outer_radius(f.radius);
        if reach > room {
            return Err(EnvError::Invalid(format!(
                "swarm.robots = {n}: the U that holds {n} robots around a {} m box reaches \
                 {reach:.2} m from its centre at the start, more than the {aw} × {ah} m arena \
                 leaves ({room:.2} m); use a larger world.arena, more swarm.formation.rows \
                 (0 = fit) or fewer robots",
                w.boxes.size
            )));
        }
        let half_diagonal = w.boxes.size * std::f64::consts::FRAC_1_SQRT_2;
        if half_diagonal > self.task.wall_margin {
            return Err(EnvError::Invalid(format!(
                "world.boxes.size = {} m: a box placed task.wall_margin = {} m from a wall \
                 could overlap it (its half diagonal is {half_diagonal:.3} m); raise \
                 task.wall_margin to at least that",
                w.boxes.size, self.task.wall_margin
            )));
        }
        Ok(())
    }

    /// The config as TOML text (what a run folder stores).
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a Config always serialises")
    }
}

/// Why a file cannot hold the nest in both places.
const BOTH_NESTS: &str = "the nest is given twice, as [world.nest] and as [task.nest]: \
     it belongs to the task now; keep [task.nest] and remove [world.nest]";

/// The text with an old file's `[world.nest]` moved to `[task.nest]`, or
/// `None` when there is nothing to move (or the text is not TOML: then the
/// normal parse reports it).
fn legacy_nest_toml(text: &str) -> Result<Option<String>> {
    let Ok(mut table) = toml::from_str::<toml::Table>(text) else {
        return Ok(None);
    };
    let Some(world) = table.get_mut("world").and_then(toml::Value::as_table_mut) else {
        return Ok(None);
    };
    let Some(nest) = world.remove("nest") else {
        return Ok(None);
    };
    let task = table
        .entry("task")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(task) = task.as_table_mut() else {
        return Ok(None);
    };
    if task.contains_key("nest") {
        return Err(EnvError::Invalid(BOTH_NESTS.into()));
    }
    task.insert("nest".into(), nest);
    Ok(Some(
        toml::to_string(&table).expect("a parsed table re-encodes"),
    ))
}

/// [`legacy_nest_toml`] for the same tables written as JSON.
fn legacy_nest_json(text: &str) -> Result<Option<serde_json::Value>> {
    let Ok(mut v) = serde_json::from_str::<serde_json::Value>(text) else {
        return Ok(None);
    };
    let Some(nest) = v
        .get_mut("world")
        .and_then(serde_json::Value::as_object_mut)
        .and_then(|w| w.remove("nest"))
    else {
        return Ok(None);
    };
    let Some(root) = v.as_object_mut() else {
        return Ok(None);
    };
    let task = root
        .entry("task")
        .or_insert_with(|| serde_json::Value::Object(Default::default()));
    let Some(task) = task.as_object_mut() else {
        return Ok(None);
    };
    if task.contains_key("nest") {
        return Err(EnvError::Invalid(BOTH_NESTS.into()));
    }
    task.insert("nest".into(), nest);
    Ok(Some(v))
}
