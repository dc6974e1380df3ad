//! Throughput measurements behind `forage bench`.
//!
//! A report is a list of [`Section`]s ([`SECTIONS`]: `sim`, `fuzzy`, `policy`, `cmaes`,
//! `strategies`, `episodes`, `split`, then `engines`, `split-fast` and `scaling`), each a list of named
//! figures; `--only` picks some. `sim`, `episodes` and `split` run the default engine (rapier);
//! `engines` measures both engines side by side on the same scenes and seeds. Every figure is the median
//! over several repeats (with the smallest and largest repeat), measured on one
//! thread unless its section says "all cores".
//!
//! One file per section (`sim`, `fuzzy`, `policy`, `cmaes`, `strategies`,
//! `episodes`, `split`, `engines`, `scaling`); the scenes they share are in `setup`, the
//! report's types and its table in `report`. This file runs the sections in order.
mod cmaes;
mod engines;
mod episodes;
mod fuzzy;
mod policy;
mod report;
mod scaling;
mod setup;
mod sim;
mod split;
mod strategies;

pub use fuzzy::bench_fuzzy;
pub use policy::bench_policy;
pub use report::{BenchReport, Figure, Section};
pub use sim::{bench_sim, SimBench};

use cmaes::bench_cmaes;
use engines::bench_engines;
use episodes::bench_episodes;
use forage_sim::PhysicsEngine;
use scaling::bench_scaling;
use split::bench_split;
use strategies::bench_strategies;

/// How long to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Fewer, shorter repeats (seconds instead of tens of seconds; noisier figures).
    pub quick: bool,
    /// Repeats per figure; the median is reported.
    pub repeats: usize,
    /// Only these sections (names of [`SECTIONS`]); empty: all.
    pub only: Vec<String>,
}

/// Every section's name, in report order.
pub const SECTIONS: [&str; 10] = [
    "sim",
    "fuzzy",
    "policy",
    "cmaes",
    "strategies",
    "episodes",
    "split",
    "engines",
    "split-fast",
    "scaling",
];

impl BenchOptions {
    /// The defaults for a full (`quick = false`) or quick run.
    pub fn new(quick: bool) -> BenchOptions {
        BenchOptions {
            quick,
            repeats: if quick { 3 } else { 7 },
            only: Vec::new(),
        }
    }

    /// `full` for a normal run, `full / 10` (at least 1) for a quick one.
    fn scale(&self, full: usize) -> usize {
        if self.quick {
            (full / 10).max(1)
        } else {
            full
        }
    }
}

/// The 1-minute load average from `/proc/loadavg`, if there is one.
fn load_average() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Run every benchmark section (or those `opts.only` names).
pub fn run_all(opts: &BenchOptions) -> BenchReport {
    let load_average = load_average();
    let want = |name: &str| opts.only.is_empty() || opts.only.iter().any(|s| s == name);
    let mut sections = Vec::new();
    if want("sim") {
        sections.push(bench_sim(opts).section());
    }
    if want("fuzzy") {
        sections.push(bench_fuzzy(opts));
    }
    if want("policy") {
        sections.push(bench_policy(opts));
    }
    // `episodes` adds the CMA-ES generation to its iteration figure.
    let cma = (want("cmaes") || want("episodes")).then(|| bench_cmaes(opts));
    if let (true, Some(cma)) = (want("cmaes"), &cma) {
        sections.push(cma.section.clone());
    }
    if want("strategies") {
        sections.push(bench_strategies(opts));
    }
    if let (true, Some(cma)) = (want("episodes"), &cma) {
        sections.push(bench_episodes(opts, cma));
    }
    if want("split") {
        sections.push(bench_split(opts, PhysicsEngine::Rapier));
    }
    if want("engines") {
        sections.push(bench_engines(opts));
    }
    if want("split-fast") {
        sections.push(bench_split(opts, PhysicsEngine::Fast));
    }
    if want("scaling") {
        sections.push(bench_scaling(opts));
    }
    BenchReport {
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        quick: opts.quick,
        load_average,
        sections,
    }
}

#[cfg(test)]
mod tests;
