//! The scenario: a config (file, dict or the defaults) with the CLI's setting
//! overrides, checked once, and the prepared environment every env clones.
use std::path::Path;

use forage_env::config::Config;
use forage_env::setting::{Overrides, Setting};
use forage_env::sim::PhysicsEngine;
use forage_env::swarm::LowerLayer;
use forage_env::task::Foraging;
use pyo3::prelude::*;

use crate::err;

/// A checked scenario and its prepared world (cloned by every env built from it).
#[pyclass(module = "forage._forage", frozen)]
pub struct Scenario {
    pub(crate) cfg: Config,
    pub(crate) template: Foraging,
}

/// Refuse a list where the config has a table: serde reads a struct from a JSON
/// array field by field, so `{"task": [1]}` would silently set the first field.
fn tables_are_tables(json: &str) -> Result<(), forage_env::EnvError> {
    fn walk(
        given: &serde_json::Value,
        shape: &serde_json::Value,
        at: &str,
    ) -> Result<(), forage_env::EnvError> {
        let serde_json::Value::Object(table) = shape else {
            return Ok(());
        };
        let serde_json::Value::Object(given) = given else {
            let what = if at.is_empty() { "config" } else { at };
            let kind = match given {
                serde_json::Value::Array(_) => "a list",
                serde_json::Value::String(_) => "a string",
                serde_json::Value::Number(_) => "a number",
                serde_json::Value::Bool(_) => "a bool",
                _ => "null",
            };
            return Err(forage_env::EnvError::Invalid(format!(
                "config: {what} must be a table (a dict), not {kind}"
            )));
        };
        for (k, v) in given {
            if let Some(s) = table.get(k) {
                let sub = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                walk(v, s, &sub)?;
            }
        }
        Ok(())
    }
    // Not JSON, or unknown keys: Config::from_json_str reports those.
    let Ok(given) = serde_json::from_str::<serde_json::Value>(json) else {
        return Ok(());
    };
    let shape = serde_json::to_value(Config::default()).expect("a Config always serialises");
    walk(&given, &shape, "")
}

/// `config` with the keyword overrides, the way `forage eval --config ... --robots ...` builds it.
#[allow(clippy::too_many_arguments)]
fn build(
    config_path: Option<&str>,
    config_json: Option<&str>,
    rules: Option<&str>,
    engine: Option<&str>,
    controller: Option<&str>,
    settings: [(Setting, Option<f64>); 5],
) -> Result<(Config, Foraging), forage_env::EnvError> {
    let mut cfg = match (config_path, config_json) {
        (Some(p), _) => Config::load(Path::new(p))?,
        (None, Some(j)) => {
            tables_are_tables(j)?;
            Config::from_json_str(j, "config")?
        }
        (None, None) => Config::default(),
    };
    if let Some(r) = rules {
        cfg.swarm.rules = r.to_string();
    }
    if let Some(e) = engine {
        cfg.world.physics.engine =
            serde_json::from_value::<PhysicsEngine>(serde_json::Value::String(e.to_string()))
                .map_err(|_| {
                    forage_env::EnvError::Invalid(format!(
                        "engine = {e:?}: expected \"rapier\" or \"fast\""
                    ))
                })?;
    }
    if let Some(c) = controller {
        cfg.swarm.controller =
            serde_json::from_value::<LowerLayer>(serde_json::Value::String(c.to_string()))
                .map_err(|_| {
                    forage_env::EnvError::Invalid(format!(
                        "controller = {c:?}: expected \"fuzzy\", \"go-to-point\" or \"end-to-end\""
                    ))
                })?;
    }
    let mut o = Overrides::default();
    for (s, v) in settings {
        if let Some(v) = v {
            o.push(s, v);
        }
    }
    let cfg = o.apply(&cfg, "")?;
    let env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
    Ok((cfg, env))
}

#[pymethods]
impl Scenario {
    /// Build and check a scenario (see `forage.ForagingEnv` for the arguments).
    #[new]
    #[pyo3(signature = (config_path=None, config_json=None, *, rules=None, engine=None, controller=None, robots=None, box_mass=None, box_size=None, boxes=None, max_steps=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        config_path: Option<&str>,
        config_json: Option<&str>,
        rules: Option<&str>,
        engine: Option<&str>,
        controller: Option<&str>,
        robots: Option<f64>,
        box_mass: Option<f64>,
        box_size: Option<f64>,
        boxes: Option<f64>,
        max_steps: Option<f64>,
    ) -> PyResult<Scenario> {
        let settings = [
            (Setting::Robots, robots),
            (Setting::BoxMass, box_mass),
            (Setting::BoxSize, box_size),
            (Setting::Boxes, boxes),
            (Setting::Steps, max_steps),
        ];
        let (cfg, template) = build(
            config_path,
            config_json,
            rules,
            engine,
            controller,
            settings,
        )
        .map_err(err)?;
        Ok(Scenario { cfg, template })
    }

    /// The whole config as TOML (what `configs/paper.toml` would hold).
    fn to_toml(&self) -> String {
        self.cfg.to_toml()
    }

    /// Lower bounds of the observation entries (the scenario's term table).
    #[getter]
    fn observation_low(&self) -> Vec<f64> {
        self.template.observation_bounds().0.to_vec()
    }

    /// Upper bounds of the observation entries (the scenario's term table).
    #[getter]
    fn observation_high(&self) -> Vec<f64> {
        self.template.observation_bounds().1.to_vec()
    }

    /// The observation entries' names, in order (the trace's `obs_<name>`
    /// columns; a policy file's `metadata.observation`).
    #[getter]
    fn observation_names(&self) -> Vec<&'static str> {
        forage_env::observation::names(forage_env::task::foraging::TERMS)
    }

    /// Bound of every action entry: actions lie in [-bound, bound] (values outside are clipped).
    #[getter]
    fn action_bound(&self) -> f64 {
        forage_env::task::foraging::ACT_BOUND
    }

    /// Robots in the swarm.
    #[getter]
    fn robots(&self) -> usize {
        self.cfg.swarm.robots
    }

    /// Episode length in macro steps.
    #[getter]
    fn max_steps(&self) -> usize {
        self.cfg.task.max_steps
    }

    /// What drives each robot (`swarm.controller`): "fuzzy", "go-to-point" or "end-to-end".
    #[getter]
    fn controller(&self) -> &'static str {
        self.cfg.swarm.controller.name()
    }

    /// LiDAR beams per robot.
    #[getter]
    fn beams(&self) -> usize {
        self.cfg.world.lidar.angles_deg.len()
    }

    /// LiDAR maximum range (m).
    #[getter]
    fn lidar_range(&self) -> f64 {
        self.cfg.world.lidar.range_max
    }

    /// Largest wheel speed (m/s): a robot's v_trans bound.
    #[getter]
    fn max_wheel_speed(&self) -> f64 {
        self.cfg.world.robot.max_wheel_speed
    }

    /// Wheel base (m): a robot's v_rot bound is 2 × max_wheel_speed / wheel_base.
    #[getter]
    fn wheel_base(&self) -> f64 {
        self.cfg.world.robot.wheel_base
    }

    /// Length of one macro step (s).
    #[getter]
    fn macro_step(&self) -> f64 {
        self.cfg.task.macro_step
    }

    /// Arena (width, height) in m.
    #[getter]
    fn arena(&self) -> (f64, f64) {
        (self.cfg.world.arena.width, self.cfg.world.arena.height)
    }
}
