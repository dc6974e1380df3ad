//! The CMA-ES against PPO comparison (`forage::compare`) as a program:
//! `cargo run --release --example ppo_vs_cmaes -- --help`.
use clap::Parser;

/// CMA-ES against PPO at an equal budget of simulated macro steps.
#[derive(Parser, Debug)]
#[command(name = "ppo_vs_cmaes")]
struct Cli {
    #[command(flatten)]
    args: forage::cli::compare::CompareArgs,
}

fn main() {
    if let Err(e) = forage::cli::compare::run(Cli::parse().args) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
