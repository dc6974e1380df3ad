//! `[strategies]`: every evolution strategy's cost per generation, without episodes.
use super::report::{figure, Section};
use super::setup::on_threads;
use super::BenchOptions;
use crate::task::foraging::{ACT_DIM, OBS_DIM};
use forage_learn::{bench_ask_tell, CmaMode};
use forage_policy::Mlp;

/// Every evolution strategy of `forage train --algo` at the policy's
/// dimension and its default population: the optimiser's cost per generation
/// (ask + tell on a sphere, no episodes), 1 thread and all cores.
pub(super) fn bench_strategies(opts: &BenchOptions) -> Section {
    use forage_learn::{CmaEs, CmaOptions, OpenAiEs, OpenAiEsOptions, Pgpe, PgpeOptions};
    let sizes = [OBS_DIM, 64, 64, ACT_DIM];
    let n = Mlp::count_params(&sizes);
    let x0 = vec![0.0; n];
    let d = crate::train::TrainOptions::default();
    let textbook = d.textbook_cma_popsize();
    let es = |o: &BenchOptions| {
        let popsize = crate::train::TrainOptions::defaults(crate::train::algorithm("es")).popsize;
        let mut s = OpenAiEs::new(
            x0.clone(),
            OpenAiEsOptions {
                popsize,
                ..OpenAiEsOptions::default()
            },
        )
        .expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(10))
    };
    let pgpe = |o: &BenchOptions| {
        let popsize = crate::train::TrainOptions::defaults(crate::train::algorithm("pgpe")).popsize;
        let mut s = Pgpe::new(
            x0.clone(),
            PgpeOptions {
                popsize,
                ..PgpeOptions::default()
            },
        )
        .expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(10))
    };
    // SNES at its registry defaults (λ = 4 + 3 ln n), as `forage train --algo snes`.
    let snes_d = crate::train::TrainOptions::defaults(crate::train::algorithm("snes"));
    let snes = |o: &BenchOptions| {
        let opts = forage_learn::SnesOptions {
            popsize: Some(snes_d.popsize),
            ..forage_learn::SnesOptions::default()
        };
        let mut s = forage_learn::Snes::new(x0.clone(), opts).expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(10))
    };
    let sep = |o: &BenchOptions, lambda: usize| {
        let mut s = CmaEs::new(
            x0.clone(),
            0.1,
            CmaOptions {
                popsize: Some(lambda),
                mode: CmaMode::Sep,
                seed: 1,
            },
        )
        .expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(20))
    };
    let reps = if opts.quick { 2 } else { 5 };
    let mut rows: Vec<(String, Vec<f64>)> = vec![
        ("OpenAI-ES generation, λ = 200".into(), Vec::new()),
        (
            "OpenAI-ES generation, λ = 200, all cores".into(),
            Vec::new(),
        ),
        ("PGPE generation, λ = 200".into(), Vec::new()),
        ("PGPE generation, λ = 200, all cores".into(), Vec::new()),
        (
            format!("sep-CMA-ES generation, λ = {} (the default)", d.popsize),
            Vec::new(),
        ),
        (
            format!("sep-CMA-ES generation, λ = {textbook} (4 + 3 ln n)"),
            Vec::new(),
        ),
        (
            format!("SNES generation, λ = {}", snes_d.popsize),
            Vec::new(),
        ),
    ];
    for _ in 0..reps {
        rows[0].1.push(on_threads(1, || es(opts)));
        rows[1].1.push(on_threads(0, || es(opts)));
        rows[2].1.push(on_threads(1, || pgpe(opts)));
        rows[3].1.push(on_threads(0, || pgpe(opts)));
        rows[4].1.push(on_threads(1, || sep(opts, d.popsize)));
        rows[5].1.push(on_threads(1, || sep(opts, textbook)));
        rows[6].1.push(on_threads(1, || snes(opts)));
    }
    Section {
        name: "strategies".to_string(),
        setup: format!(
            "n = {n}, each strategy at its default population, ask + tell on a sphere \
             (no episodes), 1 thread unless stated; full CMA-ES (λ = 8, --preset paper) \
             is in [cmaes]"
        ),
        figures: rows
            .into_iter()
            .map(|(name, v)| figure(&name, "ms", v))
            .collect(),
    }
}
