//! The settings a user varies between runs — swarm size, box size and mass, boxes
//! per episode, episode length — as one type with one parser and one checked
//! setter, used by command-line overrides, sweeps (Tables 2–4) and randomised
//! training alike.
use crate::config::Config;
use crate::error::EnvError;
use crate::task::Foraging;

/// One setting of the scenario that experiments vary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Setting {
    /// `swarm.robots`: the number of robots (Table 4).
    Robots,
    /// `world.boxes.size`: the box side in m (Table 3).
    BoxSize,
    /// `world.boxes.mass`: the box mass in kg (Table 2).
    BoxMass,
    /// `task.boxes`: boxes per episode, delivered one after another.
    Boxes,
    /// `task.max_steps`: episode length in macro steps.
    Steps,
}

impl Setting {
    /// Every setting, in a fixed order.
    pub const ALL: [Setting; 5] = [
        Setting::Robots,
        Setting::BoxSize,
        Setting::BoxMass,
        Setting::Boxes,
        Setting::Steps,
    ];

    /// The name on the command line and in `KEY=VALUE` lists (`box-mass`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Setting::Robots => "robots",
            Setting::BoxSize => "box-size",
            Setting::BoxMass => "box-mass",
            Setting::Boxes => "boxes",
            Setting::Steps => "steps",
        }
    }

    /// The config field it sets.
    pub fn field(self) -> &'static str {
        match self {
            Setting::Robots => "swarm.robots",
            Setting::BoxSize => "world.boxes.size",
            Setting::BoxMass => "world.boxes.mass",
            Setting::Boxes => "task.boxes",
            Setting::Steps => "task.max_steps",
        }
    }

    /// Whether its values are whole numbers (counts).
    pub fn is_count(self) -> bool {
        matches!(self, Setting::Robots | Setting::Boxes | Setting::Steps)
    }

    /// Its value in `cfg`.
    pub fn get(self, cfg: &Config) -> f64 {
        match self {
            Setting::Robots => cfg.swarm.robots as f64,
            Setting::BoxSize => cfg.world.boxes.size,
            Setting::BoxMass => cfg.world.boxes.mass,
            Setting::Boxes => cfg.task.boxes as f64,
            Setting::Steps => cfg.task.max_steps as f64,
        }
    }

    /// Set `value` in `cfg`, refusing values that cannot be meant (not a number,
    /// a fraction of a robot, grams for kilograms, a box wider than the room the
    /// placement leaves). The config as a whole is not validated here; messages
    /// start with the setting's name.
    pub fn set(self, cfg: &mut Config, value: f64) -> Result<(), EnvError> {
        let name = self.name();
        let bad = |m: String| Err(EnvError::Invalid(m));
        if !value.is_finite() {
            return bad(format!("{name}: value {value} is not a number"));
        }
        if self.is_count() && (value.fract() != 0.0 || value < 1.0) {
            let what = match self {
                Setting::Robots => "robots",
                Setting::Boxes => "boxes",
                _ => "macro steps",
            };
            return bad(format!(
                "{name}: {value} is not a whole number of {what} ≥ 1"
            ));
        }
        match self {
            Setting::Robots => cfg.swarm.robots = value as usize,
            Setting::Boxes => cfg.task.boxes = value as usize,
            Setting::Steps => cfg.task.max_steps = value as usize,
            Setting::BoxMass => {
                // The paper's table is in grams: catch "500" meant as 500 g.
                if value > 50.0 {
                    return bad(format!("{name}: {value} kg is not a sensible box mass; values are in kg (the paper's 500 g is 0.5)"));
                }
                cfg.world.boxes.mass = value;
            }
            Setting::BoxSize => {
                if value > 5.0 {
                    return bad(format!("{name}: {value} m is not a sensible box size; values are in m (the paper's 20 cm is 0.2)"));
                }
                // Boxes are placed with their centre `task.wall_margin` from the walls;
                // a larger box would start inside a wall.
                let max = cfg.task.wall_margin * std::f64::consts::SQRT_2;
                if value >= max {
                    return bad(format!("{name}: a {value} m box does not fit between the walls and the placement area (task.wall_margin = {} m): expected less than {max:.2} m", cfg.task.wall_margin));
                }
                cfg.world.boxes.size = value;
            }
        }
        Ok(())
    }

    /// `base` with `value` set, validated, and checked to build an environment
    /// (robots that fit in the nest, a box that fits in the arena).
    pub fn apply(self, base: &Config, value: f64) -> Result<Config, EnvError> {
        let mut c = base.clone();
        self.set(&mut c, value)?;
        let name = self.name();
        c.validate()
            .map_err(|e| e.context(format!("{name} = {value}")))?;
        Foraging::new(&c.world, &c.swarm, &c.task)
            .map_err(|e| e.context(format!("{name} = {value} ({})", self.field())))?;
        Ok(c)
    }
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Setting {
    type Err = EnvError;

    fn from_str(s: &str) -> Result<Setting, EnvError> {
        let s = s.trim();
        Setting::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Setting::ALL.iter().map(|k| k.name()).collect();
                EnvError::Invalid(format!(
                    "unknown setting `{s}` (expected one of {})",
                    names.join(", ")
                ))
            })
    }
}

/// Values for some settings, applied over a config in order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides(pub Vec<(Setting, f64)>);

impl Overrides {
    /// Add one override.
    pub fn push(&mut self, s: Setting, value: f64) {
        self.0.push((s, value));
    }

    /// `base` with every override set (each checked by [`Setting::set`]; errors
    /// prefixed with `prefix`, e.g. `--` for command-line flags), then validated.
    pub fn apply(&self, base: &Config, prefix: &str) -> Result<Config, EnvError> {
        let mut c = base.clone();
        for &(s, v) in &self.0 {
            s.set(&mut c, v)
                .map_err(|e| EnvError::Invalid(format!("{prefix}{e}")))?;
        }
        c.validate()
            .map_err(|e| e.context("after command-line overrides"))?;
        Ok(c)
    }
}
