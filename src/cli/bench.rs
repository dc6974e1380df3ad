//! `forage bench` (in progress).
use clap::Args;

/// Arguments of `forage bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {}

/// Run `forage bench`.
pub fn run(_a: BenchArgs) -> anyhow::Result<()> {
    anyhow::bail!("forage bench: not implemented yet")
}
