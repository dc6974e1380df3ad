//! `[fuzzy]`: the paper's rule base, interpreted and compiled.
use super::report::{figure, Section};
use super::BenchOptions;

/// Fuzzy engine: evaluations/s of the paper's 16-rule base on varied inputs.
pub fn bench_fuzzy(opts: &BenchOptions) -> Section {
    let engine = forage_fuzzy::Engine::from_fll(crate::swarm::controller::PAPER_RULES)
        .expect("the shipped rules/paper.fll is tested to parse");
    let n = opts.scale(400_000);
    let (mut per_s, mut us, mut c_per_s, mut c_us) = (vec![], vec![], vec![], vec![]);
    for _ in 0..opts.repeats {
        let t = forage_fuzzy::measure_throughput(&engine, n);
        per_s.push(t.per_second());
        us.push(1e6 * t.seconds / t.evaluations.max(1) as f64);
        let t = forage_fuzzy::measure_compiled_throughput(&engine, n);
        c_per_s.push(t.per_second());
        c_us.push(1e6 * t.seconds / t.evaluations.max(1) as f64);
    }
    Section {
        name: "fuzzy".to_string(),
        setup: format!(
            "rules/paper.fll ({} rules, {} inputs), 256 random input sets cycled, 1 thread",
            engine.n_rules(),
            engine.n_inputs()
        ),
        figures: vec![
            figure("fuzzy evaluations/s (interpreter)", "evals/s", per_s),
            figure("fuzzy evaluation (interpreter)", "µs", us),
            figure(
                "fuzzy evaluations/s (compiled, what the robots run)",
                "evals/s",
                c_per_s,
            ),
            figure("fuzzy evaluation (compiled)", "µs", c_us),
        ],
    }
}
