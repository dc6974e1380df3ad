//! Throughput measurements behind `forage bench`.
//!
//! A report is a list of [`Section`]s (`sim`, `fuzzy`, `policy`, `cmaes`,
//! `strategies`, `episodes`, `split`, then `engines` and `split-fast`), each a list of named
//! figures. `sim`, `episodes` and `split` run the default engine (rapier);
//! `engines` measures both engines side by side on the same scenes and seeds. Every figure is the median
//! over several repeats (with the smallest and largest repeat), measured on one
//! thread unless its section says "all cores".
//!
//! One file per section (`sim`, `fuzzy`, `policy`, `cmaes`, `strategies`,
//! `episodes`, `split`, `engines`); the scenes they share are in `setup`, the
//! report's types and its table in `report`. This file runs the sections in order.
mod cmaes;
mod engines;
mod episodes;
mod fuzzy;
mod policy;
mod report;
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
use split::bench_split;
use strategies::bench_strategies;

/// How long to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Fewer, shorter repeats (seconds instead of tens of seconds; noisier figures).
    pub quick: bool,
    /// Repeats per figure; the median is reported.
    pub repeats: usize,
}

impl BenchOptions {
    /// The defaults for a full (`quick = false`) or quick run.
    pub fn new(quick: bool) -> BenchOptions {
        BenchOptions {
            quick,
            repeats: if quick { 3 } else { 7 },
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

/// Run every benchmark section.
pub fn run_all(opts: &BenchOptions) -> BenchReport {
    let load_average = load_average();
    let sim = bench_sim(opts).section();
    let fuzzy = bench_fuzzy(opts);
    let policy = bench_policy(opts);
    let cma = bench_cmaes(opts);
    let strategies = bench_strategies(opts);
    let ep = bench_episodes(opts, &cma);
    let split = bench_split(opts, PhysicsEngine::Rapier);
    let engines = bench_engines(opts);
    let split_fast = bench_split(opts, PhysicsEngine::Fast);
    BenchReport {
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        quick: opts.quick,
        load_average,
        sections: vec![
            sim,
            fuzzy,
            policy,
            cma.section,
            strategies,
            ep,
            split,
            engines,
            split_fast,
        ],
    }
}

#[cfg(test)]
mod tests;
