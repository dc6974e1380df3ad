//! `forage render`: record one episode and draw it (final state with paths,
//! snapshots as in Figure 7, an animated GIF).
use std::path::PathBuf;

use clap::Args;

use super::common::SettingArgs;
use crate::driver::{Driver, MlpDriver, ScriptedDriver};
use crate::episode::eval_seeds;
use crate::episode::{run_episode, Trace};
use crate::render::episode::save_episode;
use crate::task::Foraging;

/// Arguments of `forage render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Policy file; without it the scripted baseline drives.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    #[command(flatten)]
    pub setting: SettingArgs,
    /// Output folder.
    #[arg(long, default_value = "render")]
    pub out: PathBuf,
    /// Evaluation seed (episode `--episode` of it is drawn).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Which episode of the seed's evaluation sequence to draw (0-based).
    #[arg(long, default_value_t = 0)]
    pub episode: usize,
    /// Number of snapshot pictures.
    #[arg(long, default_value_t = 6)]
    pub snapshots: usize,
    /// Skip the GIF.
    #[arg(long)]
    pub no_gif: bool,
}

/// Run `forage render`.
pub fn run(a: RenderArgs) -> anyhow::Result<()> {
    let cfg = a.setting.config()?;
    let mut env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
    let (mut driver, title): (Box<dyn Driver>, String) = match &a.policy {
        Some(p) => (Box::new(MlpDriver::load(p)?), p.display().to_string()),
        None => (Box::new(ScriptedDriver::new()), "scripted baseline".into()),
    };
    let seed = *eval_seeds(a.seed, a.episode + 1).last().expect("n ≥ 1");
    let mut trace = Trace::default();
    let stats = run_episode(&mut env, driver.as_mut(), seed, Some(&mut trace));
    let files = save_episode(&trace, &a.out, &title, a.snapshots, !a.no_gif)?;
    println!(
        "episode seed {seed}: {} after {} steps, {} box(es) delivered, final box–goal {:.2} m, return {:.1}",
        if stats.success { "SUCCESS" } else { "failed" },
        stats.steps,
        stats.delivered,
        stats.final_distance,
        stats.ret
    );
    for f in files {
        println!("wrote {}", f.display());
    }
    Ok(())
}
