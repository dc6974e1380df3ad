//! `forage <command>`: argument parsing only; each command calls into the library.
use clap::{Parser, Subcommand};

pub mod bench;
pub mod fuzzy;
pub mod sim;

/// forage: swarm foraging with fuzzy microscopic controllers and a learned formation policy.
#[derive(Parser, Debug)]
#[command(name = "forage", version, about, long_about = None)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run a short scripted scene (robots driving, pushing a box) and draw it to a PNG.
    Sim(sim::SimArgs),
    /// Evaluate or plot a fuzzy rule base (FLL) on its own.
    Fuzzy(fuzzy::FuzzyArgs),
    /// Measure throughput: physics steps/s, LiDAR scans/s, fuzzy evaluations/s, ...
    Bench(bench::BenchArgs),
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Sim(a) => sim::run(a),
        Command::Fuzzy(a) => fuzzy::run(a),
        Command::Bench(a) => bench::run(a),
    }
}
