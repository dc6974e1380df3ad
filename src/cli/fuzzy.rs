//! `forage fuzzy` (in progress).
use clap::Args;

/// Arguments of `forage fuzzy`.
#[derive(Args, Debug)]
pub struct FuzzyArgs {}

/// Run `forage fuzzy`.
pub fn run(_a: FuzzyArgs) -> anyhow::Result<()> {
    anyhow::bail!("forage fuzzy: not implemented yet")
}
