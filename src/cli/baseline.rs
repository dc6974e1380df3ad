//! `forage baseline`: the scripted formation driver (no learning) as a reference.
use clap::Args;

use super::eval::{evaluate, EpisodeArgs};
use crate::driver::ScriptedDriver;

/// Arguments of `forage baseline`.
#[derive(Args, Debug)]
pub struct BaselineArgs {
    #[command(flatten)]
    pub episodes: EpisodeArgs,
}

/// Run `forage baseline`.
pub fn run(a: BaselineArgs) -> anyhow::Result<()> {
    let cfg = a.episodes.setting.config()?;
    if cfg.swarm.controller == crate::swarm::LowerLayer::EndToEnd {
        anyhow::bail!(
            "--controller end-to-end: the scripted baseline moves the formation, which \
             end-to-end robots do not follow (use fuzzy or go-to-point)"
        );
    }
    let mut header =
        vec!["scripted baseline  (hand-written formation driver, no learning)".to_string()];
    if cfg.world.physics.engine != forage_sim::PhysicsEngine::default()
        || cfg.swarm.controller != crate::swarm::LowerLayer::default()
    {
        header.push(super::eval::setting_line(&cfg));
    }
    evaluate(
        &a.episodes,
        &cfg,
        &ScriptedDriver::new(),
        "baseline",
        &header,
    )
}
