//! The CMA-ES against PPO comparison as a program of its own, on the library
//! (`forage::compare`), not on the CLI: `cargo run --release --example
//! ppo_vs_cmaes -- --help`. `forage compare` is the same comparison with every
//! setting flag; this example shows what a program needs to run it.
use std::path::PathBuf;

use clap::Parser;
use forage::compare::{run_compare, CompareOptions};
use forage::config::Config;

/// CMA-ES against PPO at an equal budget of simulated macro steps.
#[derive(Parser, Debug)]
#[command(name = "ppo_vs_cmaes")]
struct Cli {
    /// Scenario config (TOML), used as it is; default: the paper's setting,
    /// trained on the fast engine like `forage train`.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Folder of the run folders, summary.md and summary.json.
    #[arg(long, default_value = "runs/compare")]
    out: PathBuf,
    /// Training budget of every run, in simulated macro steps.
    #[arg(long, default_value_t = 400_000)]
    budget: u64,
    /// Run seeds (one run of every algorithm per seed).
    #[arg(long, value_delimiter = ',', default_value = "1,2,3")]
    seeds: Vec<u64>,
    /// The algorithms compared (names of `forage train --algo`).
    #[arg(
        long,
        value_enum,
        value_delimiter = ',',
        default_value = "cmaes,sepcma,ppo"
    )]
    algos: Vec<forage::learn::Algorithm>,
    /// PPO batch sizes to compare, in whole episodes per update.
    #[arg(long, value_delimiter = ',', default_value = "3,12,48")]
    batches: Vec<usize>,
    /// Held-out evaluation episodes for each run's final and best policy.
    #[arg(long, default_value_t = 40)]
    eval_episodes: usize,
    /// The plot (PNG).
    #[arg(long, default_value = "docs/ppo_vs_cmaes.png")]
    png: PathBuf,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Only redraw the plot and the table from the run folders.
    #[arg(long)]
    plot_only: bool,
}

fn main() {
    let a = Cli::parse();
    let run = || -> anyhow::Result<()> {
        let mut config = Config::load_or_default(a.config.as_deref())?;
        if a.config.is_none() {
            // The paper's setting names no engine: train where `forage train` does.
            config.world.physics.engine = forage::train::TRAIN_ENGINE;
        }
        let table = run_compare(&CompareOptions {
            config,
            out: a.out.clone(),
            budget: a.budget,
            seeds: a.seeds.clone(),
            algos: a.algos.clone(),
            batches: a.batches.clone(),
            eval_episodes: a.eval_episodes,
            png: a.png.clone(),
            threads: a.threads,
            plot_only: a.plot_only,
        })?;
        print!("{table}");
        Ok(())
    };
    if let Err(e) = run() {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
