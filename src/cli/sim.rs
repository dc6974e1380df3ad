//! `forage sim` (in progress).
use clap::Args;

/// Arguments of `forage sim`.
#[derive(Args, Debug)]
pub struct SimArgs {}

/// Run `forage sim`.
pub fn run(_a: SimArgs) -> anyhow::Result<()> {
    anyhow::bail!("forage sim: not implemented yet")
}
