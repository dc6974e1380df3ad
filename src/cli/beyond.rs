//! `forage beyond`: the scripted baseline and any policies over the cells
//! beyond the paper's tables (src/beyond.rs); a table on stdout, the table and
//! the figures as JSON in `--out`.
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;

use super::common::EngineArg;
use crate::beyond::{markdown_table, run_cells, total_episodes, CELLS};
use crate::progress::{progress, with_threads};
use crate::swarm::SlotRule;
use crate::sweep::AnyDriver;

/// Arguments of `forage beyond`.
#[derive(Args, Debug)]
pub struct BeyondArgs {
    /// A policy file to evaluate (repeat for several); each gets a column.
    #[arg(long)]
    pub policy: Vec<PathBuf>,
    /// Also (or, without --policy, only) the scripted baseline.
    #[arg(long)]
    pub baseline: bool,
    /// Also the occlusion rule (the scripted baseline over `swarm.slots =
    /// "occlusion"`: push while the box hides the nest, else go round; docs/SCALE.md).
    #[arg(long)]
    pub occlusion: bool,
    /// Episodes per cell.
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Episodes per cell of 50 robots or more (an episode costs 25–100 of the paper's).
    #[arg(long, default_value_t = 30)]
    pub episodes_large: usize,
    /// Engine of every cell (default: rapier, the reference, as each cell's config says).
    #[arg(long, value_enum)]
    pub engine: Option<EngineArg>,
    /// Evaluation seed; cell k uses the seeds of sweep row k (held out from training).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Folder for beyond.md and beyond.json.
    #[arg(long, default_value = "beyond")]
    pub out: PathBuf,
}

/// Run `forage beyond`.
pub fn run(a: BeyondArgs) -> anyhow::Result<()> {
    if a.episodes == 0 || a.episodes_large == 0 {
        anyhow::bail!("--episodes and --episodes-large: need at least one episode per cell");
    }
    let mut drivers = Vec::new();
    for p in &a.policy {
        let name = p
            .file_name()
            .map_or(p.display().to_string(), |n| n.to_string_lossy().to_string());
        drivers.push((name, AnyDriver::policy(p)?));
    }
    if a.baseline || (a.policy.is_empty() && !a.occlusion) {
        drivers.push((
            SlotRule::Formation.baseline_name().to_string(),
            AnyDriver::baseline(),
        ));
    }
    if a.occlusion {
        drivers.push((
            SlotRule::Occlusion.baseline_name().to_string(),
            AnyDriver::occlusion(),
        ));
    }
    let total = total_episodes(drivers.len(), a.episodes, a.episodes_large)?;
    let pb = progress(total, "beyond");
    let t0 = std::time::Instant::now();
    let engine = a.engine.map(forage_sim::PhysicsEngine::from);
    let results = with_threads(a.threads, || {
        run_cells(
            &drivers,
            engine,
            a.episodes,
            a.episodes_large,
            a.seed,
            &|n| pb.inc(n),
        )
    })??;
    pb.finish_and_clear();
    let table = markdown_table(&results);
    let engine_name = results
        .first()
        .map_or("rapier".to_string(), |r| r.engine.clone());
    let head = format!(
        "Beyond the paper's tables — {} episodes a cell ({} from 50 robots), seed {}, {} engine",
        a.episodes, a.episodes_large, a.seed, engine_name
    );
    let mut md = format!("{head}\n\n{table}\n| cell | what |\n|---|---|\n");
    for c in &CELLS {
        md.push_str(&format!("| {} | {} |\n", c.name, c.what));
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create folder {}", a.out.display()))?;
    let md_path = a.out.join("beyond.md");
    crate::files::write_atomic(&md_path, md.as_bytes())?;
    let json = serde_json::json!({
        "inputs": {
            "command": "beyond",
            "policies": a.policy,
            "baseline": a.baseline || (a.policy.is_empty() && !a.occlusion),
            "occlusion": a.occlusion,
            "episodes": a.episodes,
            "episodes_large": a.episodes_large,
            "seed": a.seed,
            "engine": engine_name,
            "git_commit": crate::train::run::GIT_COMMIT,
            "wall_time_s": t0.elapsed().as_secs_f64(),
        },
        "cells": results,
    });
    let json_path = a.out.join("beyond.json");
    crate::files::write_atomic(&json_path, serde_json::to_string_pretty(&json)?.as_bytes())?;
    println!("{head}\n");
    print!("{table}");
    println!();
    println!("wall time  {:.1} s", t0.elapsed().as_secs_f64());
    println!("wrote      {}", md_path.display());
    println!("wrote      {}", json_path.display());
    Ok(())
}
