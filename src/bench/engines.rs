//! `[engines]`: rapier and the fast engine side by side on the same scenes and seeds.
use super::report::{figure, Section};
use super::setup::{
    bench_driver, bench_env_on, on_threads, paper_world_on, time_physics, vmas_robot_seconds,
};
use super::BenchOptions;
use crate::episode::{episode_seed, run_episode, run_many, SeedDomain};
use forage_sim::{PhysicsEngine, RobotId};
use rand::SeedableRng;
use std::hint::black_box;
use std::time::Instant;

/// Per-repeat samples of one engine in [`bench_engines`].
#[derive(Default)]
pub(super) struct EngineSamples {
    step_us: Vec<f64>,
    scan_us: Vec<f64>,
    macro_per_s: Vec<f64>,
    /// Robot-seconds per wall-second at VMAS's settings ([`vmas_world_on`]).
    vmas_robot_s: Vec<f64>,
}

/// Both engines side by side: the physics step and the LiDAR scan on the paper's
/// scene, and whole episodes of the paper's setting with the policy in the loop
/// (the `episodes` driver), one thread. Repeats alternate between the engines so
/// drifting load hits both alike; each ratio is the median of the per-repeat
/// ratios (rapier time / fast time).
pub(super) fn bench_engines(opts: &BenchOptions) -> Section {
    let engines = [PhysicsEngine::Rapier, PhysicsEngine::Fast];
    let n_steps = opts.scale(20_000);
    let n_scans = opts.scale(100_000);
    let episodes = if opts.quick { 1 } else { 2 };
    let driver = bench_driver();
    let mut samples: [EngineSamples; 2] = Default::default();
    on_threads(1, || {
        for rep in 0..opts.repeats {
            for (k, &e) in engines.iter().enumerate() {
                let base = paper_world_on(e);
                let mut rng = forage_sim::noise::SimRng::seed_from_u64(rep as u64);
                let mut w = base.clone();
                let secs = time_physics(&mut w, &mut rng, n_steps);
                samples[k].step_us.push(1e6 * secs / n_steps as f64);
                let mut out = [0.0; 13];
                let t = Instant::now();
                for s in 0..n_scans {
                    w.scan(RobotId(s % 3), &mut out);
                    black_box(&out);
                }
                samples[k]
                    .scan_us
                    .push(1e6 * t.elapsed().as_secs_f64() / n_scans as f64);
                samples[k]
                    .vmas_robot_s
                    .push(vmas_robot_seconds(e, rep as u64, n_steps));
                let mut env = bench_env_on(e);
                let mut d = driver.clone();
                let t = Instant::now();
                let mut steps = 0;
                for i in 0..episodes {
                    let seed = episode_seed(SeedDomain::Train, 96, rep as u64, i as u64);
                    steps += run_episode(&mut env, &mut d, seed, None).steps;
                }
                samples[k]
                    .macro_per_s
                    .push(steps as f64 / t.elapsed().as_secs_f64());
            }
        }
    });
    let [rapier, fast] = samples;
    // The fast engine on every core against one thread: the same batch of
    // episodes (24 = one default training generation's 8 candidates × 3), one
    // thread then all cores within each repeat.
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let fast_env = bench_env_on(PhysicsEngine::Fast);
    let batch = if opts.quick { 4 * cpus } else { 24 };
    let (mut fast1, mut fast_all) = (Vec::new(), Vec::new());
    for rep in 0..opts.repeats.min(3) {
        let seeds: Vec<u64> = (0..batch as u64)
            .map(|i| episode_seed(SeedDomain::Train, 95, rep as u64, i))
            .collect();
        for (threads, out) in [(1, &mut fast1), (0, &mut fast_all)] {
            let rate = on_threads(threads, || {
                let t = Instant::now();
                let steps: usize = run_many(&fast_env, &driver, &seeds)
                    .iter()
                    .map(|s| s.steps)
                    .sum();
                steps as f64 / t.elapsed().as_secs_f64()
            });
            out.push(rate);
        }
    }
    let ratio = |slow: &[f64], quick: &[f64], invert: bool| -> Vec<f64> {
        slow.iter()
            .zip(quick)
            .map(|(a, b)| if invert { b / a } else { a / b })
            .collect()
    };
    let macro_s = crate::config::Config::default().task.macro_step;
    let n_r = crate::config::Config::default().swarm.robots as f64;
    let mut figures = Vec::new();
    for (name, unit, r, f, invert) in [
        ("physics step", "µs", &rapier.step_us, &fast.step_us, false),
        (
            "LiDAR scan (13 beams)",
            "µs",
            &rapier.scan_us,
            &fast.scan_us,
            false,
        ),
        (
            "whole episodes: macro steps/s",
            "steps/s",
            &rapier.macro_per_s,
            &fast.macro_per_s,
            true,
        ),
    ] {
        figures.push(figure(&format!("{name}, rapier"), unit, r.clone()));
        figures.push(figure(&format!("{name}, fast"), unit, f.clone()));
        figures.push(figure(
            &format!("{name}: fast speed-up"),
            "×",
            ratio(r, f, invert),
        ));
    }
    for (name, v) in [("rapier", &rapier.macro_per_s), ("fast", &fast.macro_per_s)] {
        let ms: Vec<f64> = v.iter().map(|s| 700.0 * 1e3 / s).collect();
        figures.push(figure(&format!("700-step episode, {name}"), "ms", ms));
    }
    for (name, v) in [("rapier", &rapier.macro_per_s), ("fast", &fast.macro_per_s)] {
        let rs: Vec<f64> = v.iter().map(|s| s * macro_s * n_r).collect();
        figures.push(figure(
            &format!("robot-seconds per wall-second, {name}"),
            "robot·s/s",
            rs,
        ));
    }
    for (name, v) in [
        ("rapier", &rapier.vmas_robot_s),
        ("fast", &fast.vmas_robot_s),
    ] {
        figures.push(figure(
            &format!("robot-seconds per wall-second at VMAS's settings, {name}"),
            "robot·s/s",
            v.clone(),
        ));
    }
    figures.push(figure(
        "fast, 1 thread (batch): macro steps/s",
        "steps/s",
        fast1.clone(),
    ));
    figures.push(figure(
        &format!("fast, all cores ({cpus}): macro steps/s"),
        "steps/s",
        fast_all.clone(),
    ));
    figures.push(figure(
        "fast: all cores / 1 thread",
        "×",
        fast_all.iter().zip(&fast1).map(|(a, b)| a / b).collect(),
    ));
    Section {
        name: "engines".to_string(),
        setup: format!(
            "rapier vs fast, same scenes and seeds, 1 thread: {n_steps} physics steps and \
             {n_scans} scans of the 3-robot + 1-box scene, {episodes} episode(s) of \
             Config::default() with the `episodes` policy per repeat; speed-up = rapier \
             time / fast time, median of per-repeat ratios; VMAS's settings: the same scene \
             at dt = 0.1 s, one substep, no wheel noise, no LiDAR or controllers, new random \
             commands every step ({n_steps} steps); then {batch} fast episodes on 1 thread and \
             on all cores, per repeat"
        ),
        figures,
    }
}
