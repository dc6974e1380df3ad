//! Arguments shared by several commands.
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use crate::config::Config;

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
}

impl SettingArgs {
    /// The config file (or defaults) with the overrides applied and validated.
    pub fn config(&self) -> anyhow::Result<Config> {
        let mut c = Config::load_or_default(self.config.as_deref())?;
        if let Some(n) = self.robots {
            c.swarm.robots = n;
        }
        if let Some(m) = self.box_mass {
            c.world.boxes.mass = m;
        }
        if let Some(s) = self.box_size {
            c.world.boxes.size = s;
        }
        if let Some(b) = self.boxes {
            c.task.boxes = b;
        }
        if let Some(s) = self.steps {
            c.task.max_steps = s;
        }
        if let Some(r) = &self.rules {
            c.swarm.rules = r.display().to_string();
        }
        c.validate()
            .map_err(|e| anyhow::anyhow!("after command-line overrides: {e}"))?;
        Ok(c)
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
            crate::policy::write_atomic(p, crate::episode::episodes_csv(stats).as_bytes())
                .with_context(|| format!("writing {}", p.display()))?;
        }
        Ok(())
    }
}
