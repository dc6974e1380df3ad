//! `forage bench`: throughput figures, as a table or JSON.
use clap::Args;

/// Arguments of `forage bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Print the report as JSON (sections → figures with metric, value, unit, min, max).
    #[arg(long)]
    pub json: bool,
    /// Short run (about a tenth of the work, fewer repeats, no eigendecomposition):
    /// ~10 s instead of ~1.5 min; noisier figures.
    #[arg(long)]
    pub quick: bool,
}

/// Run `forage bench`.
pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    let opts = crate::bench::BenchOptions::new(a.quick);
    // The report goes to stdout in one piece; say on stderr that work is under way.
    tracing::info!(
        "forage bench: measuring sim, fuzzy, policy, CMA-ES, the other strategies, episodes (about {})…",
        if a.quick { "10 s" } else { "1.5 min" }
    );
    let t0 = std::time::Instant::now();
    let report = crate::bench::run_all(&opts);
    if a.json {
        let v = report.to_json(&opts, t0.elapsed().as_secs_f64());
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        print!("{}", report.to_table());
    }
    Ok(())
}
