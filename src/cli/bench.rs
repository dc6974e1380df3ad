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
    /// Only these sections, comma-separated (default: all, in this order).
    #[arg(long, value_delimiter = ',', value_parser = clap::builder::PossibleValuesParser::new(crate::bench::SECTIONS))]
    pub only: Vec<String>,
}

/// Run `forage bench`.
pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    let mut opts = crate::bench::BenchOptions::new(a.quick);
    opts.only = a.only;
    // The report goes to stdout in one piece; say on stderr that work is under way.
    let sections = if opts.only.is_empty() {
        crate::bench::SECTIONS.join(", ")
    } else {
        opts.only.join(", ")
    };
    tracing::info!(
        "forage bench: measuring {sections} (all: about {})…",
        if a.quick { "15 s" } else { "2 min" }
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
