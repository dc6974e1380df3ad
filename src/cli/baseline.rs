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
    let mut header = vec![if cfg.swarm.slots.is_formation() {
        "scripted baseline  (hand-written formation driver, no learning)"
    } else {
        "occlusion rule     (each robot pushes while the box hides the nest, else goes round; no formation, no learning)"
    }
    .to_string()];
    if cfg.world.physics.engine != forage_sim::PhysicsEngine::default()
        || cfg.swarm.controller != crate::swarm::LowerLayer::default()
        || !cfg.swarm.slots.is_formation()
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
