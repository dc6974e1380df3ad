//! `forage render`: record one episode (or read a trace file) and draw it:
//! final state with paths, snapshots as in Figure 7, an animated GIF, and/or
//! the replay viewer (one HTML file).
use std::path::PathBuf;

use clap::Args;

use super::common::SettingArgs;
use crate::driver::{Driver, MlpDriver, ScriptedDriver};
use crate::episode::eval_seeds;
use crate::episode::{run_episode, Trace};
use crate::render::episode::save_episode;
use crate::render::html::save_viewer;
use crate::task::Foraging;

/// Arguments of `forage render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Policy file; without it the scripted baseline drives.
    #[arg(long)]
    pub policy: Option<PathBuf>,
    #[command(flatten)]
    pub setting: SettingArgs,
    /// Output folder for the pictures (default `render`, or none when only --html is asked).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the replay viewer (one self-contained HTML file: play, pause, speed,
    /// scrub, formation, slots, paths, LiDAR beams, reward case) to FILE.
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
    /// Draw this trace (a CSV of `forage eval --trace DIR`) instead of running an
    /// episode; --policy, the setting flags, --seed and --episode are then unused.
    #[arg(long, value_name = "FILE")]
    pub from_trace: Option<PathBuf>,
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
    let (trace, title) = match &a.from_trace {
        Some(p) => {
            let t = Trace::load_csv(p)?;
            println!(
                "{}: episode seed {}, {} steps",
                p.display(),
                t.seed,
                t.worlds.len().saturating_sub(1)
            );
            (t, p.display().to_string())
        }
        None => record(&a)?,
    };
    let out = match (&a.out, &a.html) {
        (Some(o), _) => Some(o.clone()),
        (None, None) => Some(PathBuf::from("render")),
        (None, Some(_)) => None,
    };
    if let Some(h) = &a.html {
        save_viewer(&trace, h, &title)?;
        println!("wrote {}", h.display());
    }
    if let Some(o) = out {
        for f in save_episode(&trace, &o, &title, a.snapshots, !a.no_gif)? {
            println!("wrote {}", f.display());
        }
    }
    Ok(())
}

/// Run the episode `a` asks for and print its outcome.
fn record(a: &RenderArgs) -> anyhow::Result<(Trace, String)> {
    let cfg = a.setting.config()?;
    let mut env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
    let (mut driver, title): (Box<dyn Driver>, String) = match &a.policy {
        Some(p) => {
            let d = MlpDriver::load(p)?;
            let label = p.display().to_string();
            d.check_config(&cfg, &label)?;
            (Box::new(d), label)
        }
        None => (
            Box::new(ScriptedDriver::new()),
            cfg.swarm.slots.baseline_name().into(),
        ),
    };
    let seed = *eval_seeds(a.seed, a.episode + 1).last().expect("n ≥ 1");
    let mut trace = Trace::default();
    let stats = run_episode(&mut env, driver.as_mut(), seed, Some(&mut trace));
    println!(
        "episode seed {seed}: {} after {} steps, {} box(es) delivered, final box–goal {:.2} m, return {:.1}",
        if stats.success { "SUCCESS" } else { "failed" },
        stats.steps,
        stats.delivered,
        stats.final_distance,
        stats.ret
    );
    Ok((trace, title))
}
