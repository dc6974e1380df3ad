//! `forage <command>`: argument parsing only; each command calls into the library.
use clap::{Parser, Subcommand};

pub mod fuzzy;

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
    /// Evaluate or plot a fuzzy rule base (FLL) on its own.
    Fuzzy(fuzzy::FuzzyArgs),
}

/// Run the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Fuzzy(a) => fuzzy::run(a),
    }
}
