//! `[scaling]`: whole episodes at swarm sizes 3 to 100 on both engines, as the
//! cost of one robot's macro step (its physics, LiDAR, fuzzy control and its
//! share of the formation), and each size's cost against 3 robots'.
use super::report::{derived, figure, stats, Section};
use super::setup::on_threads;
use super::BenchOptions;
use crate::config::Config;
use crate::driver::ScriptedDriver;
use crate::episode::{episode_seed, run_episode, SeedDomain};
use crate::task::foraging::Foraging;
use forage_sim::PhysicsEngine;
use std::time::Instant;

/// The swarm sizes measured: the paper's 3, its sweeps' largest 10 (both in
/// the paper's world), then the scale presets.
const SIZES: [usize; 5] = [3, 10, 20, 50, 100];

/// The scene of `n` robots: the paper's setting (with `n` robots) up to 10,
/// the scale preset beyond; on `engine`, every episode `steps` macro steps.
fn scene(n: usize, engine: PhysicsEngine, steps: usize) -> Foraging {
    let mut cfg = if n <= 10 {
        let mut c = Config::default();
        c.swarm.robots = n;
        c
    } else {
        forage_env::presets::scale(n).expect("the shipped presets are valid")
    };
    cfg.world.physics.engine = engine;
    cfg.task.max_steps = steps;
    Foraging::new(&cfg.world, &cfg.swarm, &cfg.task).expect("a valid scene")
}

/// Seconds per robot-macro-step of `steps`-step scripted episodes of `n`
/// robots on `engine`, one per repeat (1 thread). Every repeat runs the same
/// episode, so the spread is the machine's, not the episodes'.
fn per_robot_step(n: usize, engine: PhysicsEngine, steps: usize, repeats: usize) -> Vec<f64> {
    let template = scene(n, engine, steps);
    (0..repeats)
        .map(|_| {
            on_threads(1, || {
                let mut env = template.clone();
                let mut driver = ScriptedDriver::new();
                let seed = episode_seed(SeedDomain::Train, 97, n as u64, 0);
                let t = Instant::now();
                let done = run_episode(&mut env, &mut driver, seed, None).steps;
                t.elapsed().as_secs_f64() / (done.max(1) * n) as f64
            })
        })
        .collect()
}

/// Both engines at every size of [`SIZES`].
pub(super) fn bench_scaling(opts: &BenchOptions) -> Section {
    let steps = if opts.quick { 40 } else { 150 };
    let mut figures = Vec::new();
    for (engine, name) in [
        (PhysicsEngine::Fast, "fast"),
        (PhysicsEngine::Rapier, "rapier"),
    ] {
        let mut base = None;
        for n in SIZES {
            let us: Vec<f64> = per_robot_step(n, engine, steps, opts.repeats)
                .into_iter()
                .map(|s| s * 1e6)
                .collect();
            let (m, lo, hi) = stats(us.clone());
            figures.push(figure(
                &format!("{name}, {n} robots: per robot-macro-step"),
                "µs",
                us,
            ));
            match base {
                None => base = Some((m, lo, hi)),
                Some((b, blo, bhi)) => figures.push(derived(
                    &format!("{name}, {n} robots / 3 robots"),
                    "×",
                    m / b,
                    lo / bhi,
                    hi / blo,
                )),
            }
        }
    }
    Section {
        name: "scaling".to_string(),
        setup: format!(
            "scripted baseline, {steps} macro steps an episode from the nest (episodes that \
             deliver sooner count their own steps); 3 and 10 robots in the paper's setting, \
             20, 50 and 100 in configs/scale/robots-N.toml; the same episode every repeat"
        ),
        figures,
    }
}
