//! `forage paper`: the three sweeps and every figure in one run, into one report.
use std::path::PathBuf;

use clap::Args;

use super::common::RunArgs;
use crate::config::Config;
use crate::paper::{run_paper, PaperOptions, PolicySource};
use crate::progress::with_threads;
use crate::train::TrainOptions;

/// Arguments of `forage paper`.
#[derive(Args, Debug)]
#[command(mut_arg("episodes", |a| a.help("Episodes per sweep row (the paper: 100)")))]
#[command(mut_arg("seed", |a| a.help("Evaluation seed (also the training seed with --train)")))]
pub struct PaperArgs {
    /// Output folder (index.md, sweeps/, figures).
    #[arg(long, default_value = "report")]
    pub out: PathBuf,
    /// Policy file to evaluate (default: policies/paper.json).
    #[arg(long, conflicts_with_all = ["train", "baseline"])]
    pub policy: Option<PathBuf>,
    /// Train a policy first (the defaults of `forage train`, on the fast
    /// engine) into <out>/train/ and use its best.json.
    #[arg(long, conflicts_with = "baseline")]
    pub train: bool,
    /// Use the scripted baseline driver instead of a policy.
    #[arg(long)]
    pub baseline: bool,
    /// Base scenario config (TOML); default: the paper's setting.
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the episode length in macro steps (the paper: 700).
    #[arg(long)]
    pub steps: Option<usize>,
    #[command(flatten)]
    pub run: RunArgs,
}

/// Run `forage paper`.
pub fn run(a: PaperArgs) -> anyhow::Result<()> {
    let mut config = Config::load_or_default(a.config.as_deref())?;
    if let Some(s) = a.steps {
        config.task.max_steps = s;
        config
            .validate()
            .map_err(|e| anyhow::anyhow!("after --steps {s}: {e}"))?;
    }
    let config_source = match &a.config {
        Some(p) => format!("`{}`", p.display()),
        None => "defaults (= configs/paper.toml)".into(),
    } + &a.steps.map_or(String::new(), |s| format!(", --steps {s}"));
    let policy = if a.baseline {
        PolicySource::Baseline
    } else if a.train {
        PolicySource::Train(
            Box::new(TrainOptions {
                seed: a.run.seed,
                ..TrainOptions::default()
            }),
            1,
            super::common::training_engine(&config, false, a.config.as_deref())?,
        )
    } else {
        let p = a
            .policy
            .clone()
            .unwrap_or_else(|| PathBuf::from("policies/paper.json"));
        if !p.is_file() {
            anyhow::bail!(
                "policy `{}` not found: pass --policy FILE, or --train to train one first (or --baseline)",
                p.display()
            );
        }
        PolicySource::File(p)
    };
    let command = std::iter::once("forage".to_string())
        .chain(std::env::args().skip(1))
        .collect::<Vec<_>>()
        .join(" ");
    let opts = PaperOptions {
        out: a.out.clone(),
        policy,
        config,
        config_source,
        episodes: a.run.episodes,
        seed: a.run.seed,
        quiet: false,
        command,
    };
    let rep = with_threads(a.run.threads, || run_paper(&opts))??;
    for (p, rows) in &rep.sweeps {
        println!("{}", p.table());
        print!("{}", crate::sweep::markdown_table(*p, rows));
        println!();
    }
    for n in &rep.notes {
        println!("note: {n}");
    }
    for (name, t) in &rep.stages {
        println!("{name:<16} {t:>8.1} s");
    }
    println!("{:<16} {:>8.1} s", "total", rep.wall_seconds);
    println!(
        "wrote {} files; report: {}",
        rep.files.len(),
        rep.index.display()
    );
    Ok(())
}
