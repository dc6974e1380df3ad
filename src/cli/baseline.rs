//! `forage baseline`: the scripted formation driver (no learning) as a reference.
use clap::Args;

use super::common::{EpisodesCsvArg, RunArgs, SettingArgs};
use super::eval::print_summary;
use crate::driver::ScriptedDriver;
use crate::episode::eval_seeds;
use crate::episode::Summary;
use crate::progress::run_episodes;
use crate::task::Foraging;

/// Arguments of `forage baseline`.
#[derive(Args, Debug)]
pub struct BaselineArgs {
    #[command(flatten)]
    pub setting: SettingArgs,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub csv: EpisodesCsvArg,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
}

/// Run `forage baseline`.
pub fn run(a: BaselineArgs) -> anyhow::Result<()> {
    let cfg = a.setting.config()?;
    let env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
    let seeds = eval_seeds(a.run.seed, a.run.episodes);
    let t0 = std::time::Instant::now();
    let driver = ScriptedDriver::new();
    let stats = run_episodes(&env, &driver, &seeds, a.run.threads, "baseline", a.json)?;
    let s = Summary::of(&stats);
    a.csv.write(&stats)?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&s)?);
    } else {
        println!("scripted baseline  (hand-written formation driver, no learning)");
        print_summary(&s, t0.elapsed().as_secs_f64());
    }
    Ok(())
}
