//! Arguments shared by several commands.
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;

use crate::config::Config;
use crate::setting::{Overrides, Setting};

/// The scenario and its overrides.
#[derive(Args, Debug, Clone)]
pub struct SettingArgs {
    /// Scenario config (TOML); default: the paper's setting (= configs/paper.toml).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the number of robots.
    #[arg(long)]
    pub robots: Option<usize>,
    /// Override the box mass (kg).
    #[arg(long = "box-mass")]
    pub box_mass: Option<f64>,
    /// Override the box side length (m).
    #[arg(long = "box-size")]
    pub box_size: Option<f64>,
    /// Override the number of boxes per episode (delivered one after another).
    #[arg(long)]
    pub boxes: Option<usize>,
    /// Override the episode length in macro steps (the paper: 700).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Override the rule base (FLL file).
    #[arg(long)]
    pub rules: Option<PathBuf>,
    /// Override what drives each robot (`swarm.controller`): fuzzy (the rules,
    /// the paper's), go-to-point (a plain law to the slot, no obstacle
    /// avoidance) or end-to-end (no formation: one shared network per robot).
    #[arg(long, value_enum)]
    pub controller: Option<ControllerArg>,
    /// Override where each robot's slot comes from (`swarm.slots`): the U
    /// formation (the paper's) or the occlusion rule (push while the box hides
    /// the nest, else go round it; no formation, docs/SCALE.md).
    #[arg(long, value_enum)]
    pub slots: Option<SlotsArg>,
    /// Override the world engine (`world.physics.engine`): rapier (the reference)
    /// or fast (forage-sim's own engine for this scene, same model).
    #[arg(long, value_enum)]
    pub engine: Option<EngineArg>,
    /// Override the robot platform: a platform file (`[robot]`, `[lidar]`,
    /// `[noise]`, e.g. configs/platforms/thymio2.toml) replaces the robot, its
    /// range sensor and noise whole.
    #[arg(long)]
    pub platform: Option<PathBuf>,
}

/// The engine to train on: `cfg`'s if `--engine` was given or the config
/// file at `config` names one itself, else [`crate::train::TRAIN_ENGINE`].
pub fn training_engine(
    cfg: &Config,
    engine_flag: bool,
    config: Option<&Path>,
) -> anyhow::Result<forage_sim::PhysicsEngine> {
    if engine_flag || config.map(config_names_engine).transpose()? == Some(true) {
        Ok(cfg.world.physics.engine)
    } else {
        Ok(crate::train::TRAIN_ENGINE)
    }
}

/// Whether the config file at `p` sets `[world.physics] engine` itself.
fn config_names_engine(p: &Path) -> anyhow::Result<bool> {
    // The file was parsed and validated as a Config already.
    let text =
        std::fs::read_to_string(p).with_context(|| format!("cannot read `{}`", p.display()))?;
    let v: toml::Value =
        toml::from_str(&text).with_context(|| format!("`{}` is not valid TOML", p.display()))?;
    Ok(v.get("world")
        .and_then(|w| w.get("physics"))
        .and_then(|ph| ph.get("engine"))
        .is_some())
}

/// `--engine` values.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineArg {
    /// rapier2d, the reference engine.
    Rapier,
    /// forage-sim's engine for discs, squares and four walls.
    Fast,
}

impl From<EngineArg> for forage_sim::PhysicsEngine {
    fn from(e: EngineArg) -> forage_sim::PhysicsEngine {
        match e {
            EngineArg::Rapier => forage_sim::PhysicsEngine::Rapier,
            EngineArg::Fast => forage_sim::PhysicsEngine::Fast,
        }
    }
}

/// `--controller` values.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerArg {
    /// The TSK rule base on the LiDAR zones and the slot (the paper's).
    Fuzzy,
    /// A plain go-to-point law on the slot, blind to the LiDAR.
    GoToPoint,
    /// One shared network per robot, sensing to wheels; no formation, no rules.
    EndToEnd,
}

impl From<ControllerArg> for crate::swarm::LowerLayer {
    fn from(c: ControllerArg) -> crate::swarm::LowerLayer {
        match c {
            ControllerArg::Fuzzy => crate::swarm::LowerLayer::Fuzzy,
            ControllerArg::GoToPoint => crate::swarm::LowerLayer::GoToPoint,
            ControllerArg::EndToEnd => crate::swarm::LowerLayer::EndToEnd,
        }
    }
}

/// `--slots` values.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
pub enum SlotsArg {
    /// The U formation, moved by the policy or the scripted driver.
    Formation,
    /// Each robot's own, by the occlusion rule (Chen et al. 2015).
    Occlusion,
}

impl From<SlotsArg> for crate::swarm::SlotRule {
    fn from(s: SlotsArg) -> crate::swarm::SlotRule {
        match s {
            SlotsArg::Formation => crate::swarm::SlotRule::Formation,
            SlotsArg::Occlusion => crate::swarm::SlotRule::Occlusion,
        }
    }
}

impl SettingArgs {
    /// The config file (or defaults) with the overrides applied and validated.
    pub fn config(&self) -> anyhow::Result<Config> {
        let mut c = Config::load_or_default(self.config.as_deref())?;
        if let Some(r) = &self.rules {
            c.swarm.rules = r.display().to_string();
        }
        if let Some(e) = self.engine {
            c.world.physics.engine = e.into();
        }
        if let Some(l) = self.controller {
            c.swarm.controller = l.into();
        }
        if let Some(s) = self.slots {
            c.swarm.slots = s.into();
        }
        if let Some(p) = &self.platform {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("--platform: cannot read {}", p.display()))?;
            let shown = format!("--platform {}", p.display());
            c.world
                .set_platform(forage_sim::PlatformConfig::from_toml_str(&text, &shown)?);
            c.world
                .validate()
                .map_err(|e| anyhow::anyhow!("{shown}: {e}"))?;
        }
        Ok(self.overrides().apply(&c, "--")?)
    }

    /// [`SettingArgs::config`] for training: on the fast engine
    /// ([`crate::train::TRAIN_ENGINE`]) unless `--engine` or the config file
    /// names one. Policies are still evaluated on the config's engine
    /// (rapier by default), so every held-out number checks the transfer.
    pub fn training_config(&self) -> anyhow::Result<Config> {
        let mut c = self.config()?;
        if !c.swarm.slots.is_formation() {
            anyhow::bail!(
                "swarm.slots = \"{}\": its robots take their own slots and follow no \
                 formation, so there is no policy to train (train with slots = \"formation\")",
                c.swarm.slots.name()
            );
        }
        c.world.physics.engine =
            training_engine(&c, self.engine.is_some(), self.config.as_deref())?;
        Ok(c)
    }

    /// The setting flags given, as overrides.
    pub fn overrides(&self) -> Overrides {
        let mut o = Overrides::default();
        let given = [
            (Setting::Robots, self.robots.map(|v| v as f64)),
            (Setting::BoxMass, self.box_mass),
            (Setting::BoxSize, self.box_size),
            (Setting::Boxes, self.boxes.map(|v| v as f64)),
            (Setting::Steps, self.steps.map(|v| v as f64)),
        ];
        for (s, v) in given {
            if let Some(v) = v {
                o.push(s, v);
            }
        }
        o
    }
}

/// How many evaluation episodes to run, from which seed, on how many threads.
///
/// Commands whose options mean something more specific (e.g. per sweep row) reword
/// the help with `#[command(mut_arg(..))]`; the defaults are the same everywhere.
#[derive(Args, Debug, Clone)]
pub struct RunArgs {
    /// Episodes to run.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Evaluation seed (episode seeds are derived from it; never used by training).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
}

/// Where to write the per-episode results, if anywhere.
#[derive(Args, Debug, Clone)]
pub struct EpisodesCsvArg {
    /// Also write one CSV row per episode (seed, success, steps, final distance, return) to this file.
    #[arg(long = "episodes-csv")]
    pub episodes_csv: Option<PathBuf>,
}

impl EpisodesCsvArg {
    /// Write the CSV atomically if a path was given.
    pub fn write(&self, stats: &[crate::task::EpisodeStats]) -> anyhow::Result<()> {
        if let Some(p) = &self.episodes_csv {
            crate::files::write_atomic(p, crate::episode::episodes_csv(stats).as_bytes())?;
        }
        Ok(())
    }
}

/// What produced a `--json` report (#21): the command, the policy, the config
/// file and the setting it resolved to, the seeds, the commit and the wall time.
pub(crate) fn inputs_json(
    command: &str,
    policy: Option<&str>,
    setting: &SettingArgs,
    cfg: &Config,
    run: &RunArgs,
    wall_time_s: f64,
) -> serde_json::Value {
    serde_json::json!({
        "command": command,
        "policy": policy,
        "config": setting.config.as_ref().map(|p| p.display().to_string()),
        "rules": cfg.swarm.rules,
        "controller": cfg.swarm.controller.name(),
        "slots": cfg.swarm.slots.name(),
        "robots": cfg.swarm.robots,
        "box_size_m": cfg.world.boxes.size,
        "box_mass_kg": cfg.world.boxes.mass,
        "boxes": cfg.task.boxes,
        "max_steps": cfg.task.max_steps,
        "engine": cfg.world.physics.engine.name(),
        "seed": run.seed,
        "episodes": run.episodes,
        "threads": run.threads,
        "git_commit": crate::train::run::GIT_COMMIT,
        "wall_time_s": wall_time_s,
    })
}
