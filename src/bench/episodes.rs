//! `[episodes]`: whole episodes of the default task, one thread and all cores.
use super::cmaes::CmaFigures;
use super::report::{derived, figure, stats, Section};
use super::setup::{bench_driver, bench_env, on_threads};
use super::BenchOptions;
use crate::episode::{episode_seed, run_episode, run_many, SeedDomain};
use std::time::Instant;

/// Full episodes of the default task under a fixed random policy: one thread,
/// and all cores (24 episodes = one CMA-ES training iteration).
pub(super) fn bench_episodes(opts: &BenchOptions, cma: &CmaFigures) -> Section {
    let template = bench_env();
    let driver = bench_driver();
    let (per_rep1, reps1) = if opts.quick { (1, 2) } else { (2, 5) };
    let reps_all = if opts.quick { 1 } else { 3 };
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());

    let mut steps1 = Vec::new();
    let mut eps1 = Vec::new();
    let mut max_steps = 0;
    for rep in 0..reps1 {
        let (steps, secs) = on_threads(1, || {
            let mut env = template.clone();
            let mut d = driver.clone();
            let t = Instant::now();
            let mut steps = 0;
            for i in 0..per_rep1 {
                let seed = episode_seed(SeedDomain::Train, 99, rep as u64, i as u64);
                steps += run_episode(&mut env, &mut d, seed, None).steps;
            }
            (steps, t.elapsed().as_secs_f64())
        });
        max_steps = max_steps.max(steps / per_rep1);
        steps1.push(steps as f64 / secs);
        eps1.push(per_rep1 as f64 / secs);
    }

    let mut steps_all = Vec::new();
    let mut eps_all = Vec::new();
    let mut iter_s = Vec::new();
    for rep in 0..reps_all {
        let seeds: Vec<u64> = (0..24)
            .map(|i| episode_seed(SeedDomain::Train, 98, rep as u64, i))
            .collect();
        let (steps, secs) = on_threads(0, || {
            let t = Instant::now();
            let stats = run_many(&template, &driver, &seeds);
            let steps: usize = stats.iter().map(|s| s.steps).sum();
            (steps, t.elapsed().as_secs_f64())
        });
        steps_all.push(steps as f64 / secs);
        eps_all.push(24.0 / secs);
        iter_s.push(secs);
    }
    let (s1, s1lo, s1hi) = stats(steps1.clone());
    let (sa, salo, sahi) = stats(steps_all.clone());
    let (it, itlo, ithi) = stats(iter_s.clone());
    let eig = cma.eig_per_gen_s.unwrap_or(0.0);
    let gen = cma.full_gen_all_s + eig;
    let mut figures = vec![
        figure("macro steps/s, 1 thread", "steps/s", steps1),
        figure("episodes/s, 1 thread", "episodes/s", eps1),
        figure(
            &format!("macro steps/s, all cores ({cpus})"),
            "steps/s",
            steps_all,
        ),
        figure(
            &format!("episodes/s, all cores ({cpus})"),
            "episodes/s",
            eps_all,
        ),
        derived(
            "all cores / 1 thread (macro steps/s)",
            "×",
            sa / s1,
            salo / s1hi,
            sahi / s1lo,
        ),
        figure("training iteration: 24 episodes, all cores", "s", iter_s),
        derived(
            "CMA-ES iteration ≈ 24 episodes + generation",
            "s",
            it + gen,
            itlo + gen,
            ithi + gen,
        ),
    ];
    // Physics steps per wall second inside episodes, for comparison with `sim`.
    let ppm = template.physics_per_macro() as f64;
    figures.push(derived(
        "simulated physics steps/s, all included, 1 thr.",
        "steps/s",
        s1 * ppm,
        s1lo * ppm,
        s1hi * ppm,
    ));
    Section {
            name: "episodes".to_string(),
            setup: format!(
                "Config::default() (3 robots, 1 box, ≤ 700 macro steps of 2/3 s; here {max_steps} steps/episode), \
                 fixed random 6-64-64-3 policy (a first-generation CMA-ES candidate); \
                 CMA-ES iteration adds the all-cores full generation{}",
                if cma.eig_per_gen_s.is_some() {
                    " and the amortised eigendecomposition"
                } else {
                    " (eigendecomposition not measured in --quick)"
                }
            ),
            figures,
    }
}
