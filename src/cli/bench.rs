//! `forage bench`: throughput figures, as a table or JSON.
use clap::Args;

/// Arguments of `forage bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print the report as JSON (sections → figures with metric, value, unit, min, max).
    #[arg(long)]
    pub json: bool,
    /// Short run (about a tenth of the work, 3 repeats): for a smoke test; noisier figures.
    #[arg(long)]
    pub quick: bool,
}

/// Run `forage bench`.
pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    let opts = crate::bench::BenchOptions::new(a.quick);
    let report = crate::bench::run_all(&opts);
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_table());
    }
    Ok(())
}
