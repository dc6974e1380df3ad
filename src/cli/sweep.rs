//! `forage sweep`: one setting over a list of values (the paper's Tables 2–4),
//! ours beside the paper's; table or JSON on stdout, CSV + bar chart in `--out`.
use std::path::PathBuf;

use clap::Args;

use super::common::{inputs_json, RunArgs, SettingArgs};
use crate::progress::{progress, with_threads};
use crate::sweep::{markdown_table, parse_values, run_sweep, save_sweep, AnyDriver, Param};

/// Arguments of `forage sweep`.
#[derive(Args, Debug)]
#[command(mut_arg("episodes", |a| a.help("Episodes per value (the paper: 100)")))]
#[command(mut_arg("seed", |a| a.help("Evaluation seed; row k uses episode seeds (seed, group k + 1, i)")))]
pub struct SweepArgs {
    /// Policy file (JSON) written by `forage train`.
    #[arg(
        long,
        required_unless_present = "baseline",
        conflicts_with = "baseline"
    )]
    pub policy: Option<PathBuf>,
    /// Sweep the scripted baseline driver instead of a policy.
    #[arg(long)]
    pub baseline: bool,
    /// What to vary: box-mass (kg), box-size (m) or robots.
    #[arg(long)]
    pub param: Param,
    /// Comma-separated values in kg, m or robots; default: the paper's (e.g. 0.5,1,1.5,2).
    #[arg(long, allow_hyphen_values = true)]
    pub values: Option<String>,
    /// The base setting; the swept value overrides the same field.
    #[command(flatten)]
    pub setting: SettingArgs,
    #[command(flatten)]
    pub run: RunArgs,
    /// Print JSON instead of a table: `inputs` (what produced it) and `rows`.
    #[arg(long)]
    pub json: bool,
    /// Folder for `<param>.csv` and `<param>.png`.
    #[arg(long, default_value = "sweeps")]
    pub out: PathBuf,
}

/// Run `forage sweep`.
pub fn run(a: SweepArgs) -> anyhow::Result<()> {
    let base = a.setting.config()?;
    let values = match &a.values {
        Some(v) => parse_values(v)?,
        None => a.param.paper_values(),
    };
    // Fail on a bad value before loading anything or running an episode.
    for &v in &values {
        a.param.apply(&base, v)?;
    }
    let (driver, who) = match &a.policy {
        Some(p) => (AnyDriver::policy(p)?, p.display().to_string()),
        None if !base.swarm.slots.is_formation() => (
            AnyDriver::occlusion(),
            base.swarm.slots.baseline_name().to_string(),
        ),
        None => (
            AnyDriver::baseline(),
            base.swarm.slots.baseline_name().to_string(),
        ),
    };
    driver.check_layer(&base, &who)?;
    let pb = progress(
        (values.len() * a.run.episodes) as u64,
        &format!("sweep {}", a.param.name()),
    );
    if a.json {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let t0 = std::time::Instant::now();
    let rows = with_threads(a.run.threads, || {
        run_sweep(
            &base,
            a.param,
            &values,
            &driver,
            a.run.episodes,
            a.run.seed,
            &|n| pb.inc(n),
        )
    })??;
    pb.finish_and_clear();
    // The chart names the policy by its file name only: a long path would not fit.
    let short = a
        .policy
        .as_deref()
        .and_then(|p| p.file_name())
        .map_or(who.clone(), |n| n.to_string_lossy().to_string());
    let (csv, png) = save_sweep(&a.out, a.param, &rows, &short)?;
    if a.json {
        let mut inputs = inputs_json(
            "sweep",
            a.policy.as_deref().and_then(|p| p.to_str()),
            &a.setting,
            &base,
            &a.run,
            t0.elapsed().as_secs_f64(),
        );
        inputs["param"] = a.param.name().into();
        inputs["values"] = values.clone().into();
        let report = serde_json::json!({ "inputs": inputs, "rows": rows });
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{} — {who}, {} episodes per value, seed {}",
            a.param.table(),
            a.run.episodes,
            a.run.seed
        );
        println!();
        print!("{}", markdown_table(a.param, &rows));
        println!();
        println!("wall time  {:.1} s", t0.elapsed().as_secs_f64());
        println!("wrote      {}", csv.display());
        println!("wrote      {}", png.display());
        println!("wrote      {}", png.with_extension("svg").display());
    }
    Ok(())
}
