//! `forage train`: learn a formation policy with CMA-ES (the paper's method).
use std::path::PathBuf;

use clap::Args;

use super::common::{progress, with_threads, SettingArgs};
use crate::train::{train, TrainOptions};

/// Arguments of `forage train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    #[command(flatten)]
    pub setting: SettingArgs,
    /// Run folder: config used, log.csv, checkpoints, best.json, mean.json, curve.png.
    #[arg(long, default_value = "runs/paper")]
    pub out: PathBuf,
    /// Iterations (generations) in total, counting those of a resumed run.
    #[arg(long, default_value_t = 200)]
    pub iterations: usize,
    /// Run seed (network init, CMA-ES sampling, training episodes).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// CMA-ES covariance: `full` (the paper) or `sep` (diagonal).
    #[arg(long, default_value = "full")]
    pub cma: String,
    /// Population size λ.
    #[arg(long, default_value_t = 8)]
    pub popsize: usize,
    /// Initial step size σ₀.
    #[arg(long, default_value_t = 0.1)]
    pub sigma0: f64,
    /// Episodes per candidate per iteration (common to all candidates).
    #[arg(long, default_value_t = 3)]
    pub episodes: usize,
    /// Validate the CMA-ES mean and the best candidate every N iterations on
    /// held-out episodes; best.json is the best validated policy (0 = off).
    #[arg(long, default_value_t = 10)]
    pub validate_every: usize,
    /// Episodes per validation.
    #[arg(long, default_value_t = 24)]
    pub validate_episodes: usize,
    /// Hidden layer widths, comma-separated (the paper: 64,64).
    #[arg(long, value_delimiter = ',', default_value = "64,64")]
    pub hidden: Vec<usize>,
    /// Continue a killed run in --out from its last checkpoint.
    #[arg(long)]
    pub resume: bool,
}

/// Run `forage train`.
pub fn run(a: TrainArgs) -> anyhow::Result<()> {
    let cfg = a.setting.config()?;
    let opts = TrainOptions {
        iterations: a.iterations,
        seed: a.seed,
        cma: a.cma.clone(),
        popsize: a.popsize,
        sigma0: a.sigma0,
        episodes: a.episodes,
        hidden: a.hidden.clone(),
        validate_every: a.validate_every,
        validate_episodes: a.validate_episodes,
    };
    let pb = progress(a.iterations as u64, "train");
    let t0 = std::time::Instant::now();
    let log = with_threads(a.threads, || {
        train(&cfg, &opts, &a.out, a.resume, &mut |row, it| {
            pb.set_position(it as u64);
            pb.set_message(format!(
                "reward mean {:.0} max {:.0} success {:.0} %",
                row.mean_reward,
                row.max_reward,
                100.0 * row.success_rate
            ));
        })
    })??;
    pb.finish_and_clear();
    let last = log.last();
    println!("run folder      {}", a.out.display());
    println!("iterations      {}", log.len());
    if let Some(r) = last {
        println!(
            "last iteration  mean reward {:.1}, max {:.1}, success {:.0} %",
            r.mean_reward,
            r.max_reward,
            100.0 * r.success_rate
        );
    }
    println!("this session    {:.1} s wall", t0.elapsed().as_secs_f64());
    println!(
        "evaluate with   forage eval --policy {}",
        a.out.join("best.json").display()
    );
    Ok(())
}
