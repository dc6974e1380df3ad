//! `forage compare`: CMA-ES (the paper's and the default) against PPO, or any
//! algorithms of the registry, at an equal budget of simulated steps.
use std::path::PathBuf;

use clap::Args;

use super::common::SettingArgs;
use crate::compare::{run_compare, CompareOptions};

/// Arguments of the comparison.
#[derive(Args, Debug, Clone)]
pub struct CompareArgs {
    #[command(flatten)]
    pub setting: SettingArgs,
    /// Folder of the run folders (cmaes-s1, ppo-b24-s1, ...), summary.md and summary.json.
    #[arg(long, default_value = "runs/compare")]
    pub out: PathBuf,
    /// Training budget of every run, in simulated macro steps.
    #[arg(long, default_value_t = 400_000)]
    pub budget: u64,
    /// Run seeds (one run of every algorithm per seed).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    pub seeds: Vec<u64>,
    /// Algorithms to compare (any of `forage train --algo`): cmaes runs with
    /// the paper's settings, sepcma is `forage train`'s default, ppo one run
    /// per --batches, any other its own defaults.
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "cmaes,sepcma,ppo"
    )]
    pub algos: Vec<crate::learn::Algorithm>,
    /// PPO batch sizes to compare, in whole episodes per update.
    #[arg(long, value_delimiter = ',', default_value = "3,12,48")]
    pub batches: Vec<usize>,
    /// Held-out evaluation episodes for each run's final and best policy.
    #[arg(long, default_value_t = 40)]
    pub eval_episodes: usize,
    /// The plot (PNG).
    #[arg(long, default_value = "docs/ppo_vs_cmaes.png")]
    pub png: PathBuf,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Only redraw the plot and the table from the run folders.
    #[arg(long)]
    pub plot_only: bool,
}

/// Run `forage compare`.
pub fn run(a: CompareArgs) -> anyhow::Result<()> {
    let o = CompareOptions {
        // Trained and evaluated on the training engine (fast unless told).
        config: a.setting.training_config()?,
        out: a.out,
        budget: a.budget,
        seeds: a.seeds,
        algos: a.algos,
        batches: a.batches,
        eval_episodes: a.eval_episodes,
        png: a.png,
        threads: a.threads,
        plot_only: a.plot_only,
    };
    let table = run_compare(&o)?;
    print!("{table}");
    tracing::info!(
        "wrote {}, {}/summary.md, {}/summary.json",
        o.png.display(),
        o.out.display(),
        o.out.display()
    );
    Ok(())
}
