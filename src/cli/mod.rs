//! `forage <command>`: argument parsing only; each command calls into the library.
use clap::{Parser, Subcommand};

pub mod baseline;
pub mod bench;
pub mod beyond;
pub mod common;
pub mod compare;
pub mod eval;
pub mod export;
pub mod fuzzy;
pub mod paper;
pub mod render;
pub mod select;
pub mod sim;
pub mod study;
pub mod sweep;
pub mod train;

/// forage: swarm foraging with fuzzy microscopic controllers and a learned formation policy.
#[derive(Parser, Debug)]
#[command(name = "forage", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
    /// Print only warnings and errors on stderr: no progress bars or lines, no notes.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Print more on stderr: -v debug detail (e.g. each CMA-ES / ES iteration's
    /// steps, time and validation), -vv trace.
    #[arg(short, long, global = true, action = clap::ArgAction::Count)]
    pub verbose: u8,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a short scripted scene (robots driving, pushing a box) and draw it to a PNG.
    Sim(sim::SimArgs),
    /// Evaluate or plot a fuzzy rule base (FLL) on its own.
    Fuzzy(fuzzy::FuzzyArgs),
    /// Train a formation policy: sep-CMA-ES with a tanh output, 12 M macro steps on the fast engine by default (--algo cmaes --preset paper: the paper's CMA-ES).
    Train(Box<train::TrainArgs>),
    /// Ship the best session of a run whose sessions ran as separate jobs (`train --session K`).
    Select(select::SelectArgs),
    /// Evaluate a trained policy: success rate, failed box–goal distance, CV.
    Eval(eval::EvalArgs),
    /// Write a policy as an ONNX model and/or safetensors weights (docs/POLICY.md).
    Export(export::ExportArgs),
    /// Run the scripted formation driver (no learning), the reference to beat.
    Baseline(baseline::BaselineArgs),
    /// Record one episode and draw it: final state with paths, snapshots, GIF.
    Render(render::RenderArgs),
    /// Compare CMA-ES and PPO at an equal budget of simulated steps (docs/PPO.md).
    Compare(compare::CompareArgs),
    /// Measure throughput: physics steps/s, LiDAR scans/s, fuzzy evaluations/s, ...
    Bench(bench::BenchArgs),
    /// Sweep box mass, box size or swarm size (Tables 2–4), ours beside the paper's.
    Sweep(sweep::SweepArgs),
    /// Run the baseline and policies over the cells beyond the paper's tables (20–100 robots, 3 kg, corners, ...).
    Beyond(beyond::BeyondArgs),
    /// Train several variants × seeds at an equal budget and compare their shipped policies (docs/TRAINING.md).
    Study(Box<study::StudyArgs>),
    /// Run every sweep and draw every figure of the paper into one report (report/index.md).
    Paper(paper::PaperArgs),
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sim(a) => sim::run(a),
        Command::Fuzzy(a) => fuzzy::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Compare(a) => compare::run(a),
        Command::Train(a) => train::run(*a),
        Command::Select(a) => select::run(a),
        Command::Eval(a) => eval::run(a),
        Command::Export(a) => export::run(a),
        Command::Baseline(a) => baseline::run(a),
        Command::Render(a) => render::run(a),
        Command::Sweep(a) => sweep::run(a),
        Command::Beyond(a) => beyond::run(a),
        Command::Study(a) => study::run(*a),
        Command::Paper(a) => paper::run(a),
    }
}
