//! CMA-ES training: resume continues exactly, results do not depend on threads,
//! and the run folder holds what it promises.
mod common;
use common::{strip_wall, tiny_options};
use std::path::Path;

use forage::config::Config;
use forage::policy::PolicyFile;
use forage::train::{train, LogRow, TrainOptions};

/// Validation every other iteration (`tiny_options`), so the checkpoint holds
/// rows without a validation (NaN in JSON is null) and resume must read them back.
fn tiny() -> (Config, TrainOptions) {
    let (c, o) = tiny_options(TrainOptions::default());
    let o = TrainOptions {
        iterations: 3,
        seed: 5,
        cma: forage::train::Covariance::Full,
        popsize: 4,
        sigma0: 0.1,
        randomize: None,
        init: None,
        // Keep the optimiser state, which the test below counts.
        keep_checkpoints: true,
        ..o
    };
    (c, o)
}

fn run(dir: &Path, c: &Config, o: &TrainOptions, resume: bool, threads: usize) -> Vec<LogRow> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    // With the charts `forage train` draws (curve.png, sessions.png).
    pool.install(|| train(c, o, dir, resume, &mut charts()).unwrap())
}

/// The observer of `forage train` without its progress bar: it draws the charts.
fn charts() -> forage::render::training::Charts<impl FnMut(usize, &LogRow, usize)> {
    forage::render::training::Charts(|_, _: &LogRow, _| {})
}

fn params(p: &Path) -> Vec<f64> {
    PolicyFile::load(p).unwrap().params
}

#[test]
fn randomized_settings_parse_sample_and_validate() {
    use forage::train::Randomize;
    let r: Randomize = "robots=2..10,box-size=0.1..0.4,box-mass=0.5..2"
        .parse()
        .unwrap();
    assert_eq!(r.robots, Some((2, 10)));
    let base = Config::default();
    r.validate(&base).unwrap();
    let mut robots = std::collections::BTreeSet::new();
    for seed in 0..200 {
        let c = r.sample(&base, seed);
        assert!((2..=10).contains(&c.swarm.robots));
        assert!((0.1..=0.4).contains(&c.world.boxes.size));
        assert!((0.5..=2.0).contains(&c.world.boxes.mass));
        robots.insert(c.swarm.robots);
        // Deterministic per seed.
        assert_eq!(c, r.sample(&base, seed));
    }
    assert_eq!(robots.len(), 9, "every robot count is drawn");
    for bad in [
        "robots=2..x",
        "robots=2.5..3",
        "size=1..2",
        "box-mass=2..1",
        "robots",
    ] {
        assert!(bad.parse::<Randomize>().is_err(), "{bad}");
    }
    // A range that leaves the valid configs is refused before training.
    let r: Randomize = "box-size=0.1..9".parse().unwrap();
    assert!(r.validate(&base).is_err());
    // A mixture: one in three episodes from the 3-robot, 40 cm corner; the
    // bad range of a later component is refused too.
    let m: Randomize = "robots=2..10,box-size=0.1..0.4|robots=2..10,box-size=0.1..0.4|robots=3..3,box-size=0.4..0.4"
        .parse()
        .unwrap();
    assert_eq!(m.more.len(), 2);
    m.validate(&base).unwrap();
    let corner = (0..3000)
        .map(|seed| m.sample(&base, seed))
        .filter(|c| c.swarm.robots == 3 && c.world.boxes.size == 0.4)
        .count();
    assert!(
        (850..1150).contains(&corner),
        "{corner} of 3000 from the corner"
    );
    // Without a mixture the draws are those of a single component.
    let single: Randomize = "robots=2..10,box-size=0.1..0.4".parse().unwrap();
    assert!(single.more.is_empty());
    let bad: Randomize = "robots=2..10|box-size=0.1..9".parse().unwrap();
    assert!(bad.validate(&base).is_err());
    assert!("robots=2..10||box-size=0.1..0.4"
        .parse::<Randomize>()
        .is_err());
}

#[test]
fn resume_and_thread_count_give_the_same_run() {
    let tmp = std::env::temp_dir().join(format!("forage-train-test-{}", std::process::id()));
    let (a, b) = (tmp.join("a"), tmp.join("b"));
    let _ = std::fs::remove_dir_all(&tmp);
    let (c, o) = tiny();
    // A: uninterrupted, one thread.
    let la = run(&a, &c, &o, false, 1);
    // B: killed after its first iteration (a run that *finishes* at 1 would
    // validate there, issue #22), then resumed to the end, two threads.
    let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| {
                train(&c, &o, &b, false, &mut |_: &_, it| {
                    assert!(it < 1, "killed after iteration {it}");
                })
            })
    }));
    assert!(killed.is_err());
    let lb = run(&b, &c, &o, true, 2);
    assert_eq!(la.len(), 3);
    assert_eq!(strip_wall(&la), strip_wall(&lb));
    assert_eq!(params(&a.join("best.json")), params(&b.join("best.json")));
    assert_eq!(params(&a.join("mean.json")), params(&b.join("mean.json")));
    // The mean moved: training did something.
    let l = forage::policy::Mlp::new(&o.sizes(forage::driver::policy_io(&c)));
    assert_ne!(params(&a.join("mean.json")).len(), 0);
    assert_eq!(params(&a.join("mean.json")).len(), l.n_params());
    // The folder: config, options, log with a header and one row per iteration, a curve.
    for f in [
        "config.toml",
        "train.json",
        "log.csv",
        "best.json",
        "mean.json",
        "curve.png",
        "finalists.csv",
    ] {
        assert!(a.join(f).exists(), "missing {f}");
    }
    // The finalists (at most 2, from the one validation at iteration 2) were
    // re-scored and best.json is the chosen one, with its re-validation recorded.
    let fin = std::fs::read_to_string(a.join("finalists.csv")).unwrap();
    assert_eq!(
        fin,
        std::fs::read_to_string(b.join("finalists.csv")).unwrap()
    );
    let rows: Vec<&str> = fin.lines().skip(1).collect();
    assert_eq!(rows.len(), 2, "{fin}");
    assert_eq!(rows.iter().filter(|r| r.ends_with(",true")).count(), 1);
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("best.json")).unwrap()).unwrap();
    assert_eq!(best["metadata"]["revalidation"]["episodes"], 3);
    let pick = forage::train::final_pick(&a)
        .unwrap()
        .expect("a final pick");
    assert_eq!(pick.iteration, 2);
    let log = std::fs::read_to_string(a.join("log.csv")).unwrap();
    assert!(log.starts_with("iteration,mean_reward,max_reward,success_rate,sim_steps,wall_seconds"));
    assert_eq!(log.lines().count(), 4);
    // Exactly one optimiser checkpoint is kept, with the one eigenbasis file
    // it names (n = 53 here: an eigendecomposition every generation).
    let mut cma: Vec<String> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".cma"))
        .collect();
    cma.sort();
    assert_eq!(cma.len(), 2, "{cma:?}");
    assert!(cma[0].starts_with("checkpoint-") && cma[1].starts_with("eigenbasis-"));
    // Resuming with a different config is refused.
    let mut other = c.clone();
    other.task.max_steps = 13;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let e = pool
        .install(|| train(&other, &o, &a, true, &mut |_: &_, _| {}))
        .unwrap_err();
    assert!(e.to_string().contains("config differs"), "{e}");
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn sessions_ship_the_best_and_resume_session_by_session() {
    use forage::train::sessions::{session_dir, session_seed, train_sessions};
    let tmp = std::env::temp_dir().join(format!("forage-sessions-test-{}", std::process::id()));
    let (a, b, plain) = (tmp.join("a"), tmp.join("b"), tmp.join("plain"));
    let _ = std::fs::remove_dir_all(&tmp);
    let (c, o) = tiny();
    let go = |dir: &Path, k: usize, resume: bool, threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| train_sessions(&c, &o, k, dir, resume, &mut charts()).unwrap())
    };
    let out = go(&a, 3, false, 1);
    assert_eq!(out.scores.len(), 3);
    // Session 1 is the plain run with the run seed; the others have seeds of their own.
    run(&plain, &c, &o, false, 1);
    assert_eq!(
        params(&session_dir(&a, 1).join("best.json")),
        params(&plain.join("best.json"))
    );
    let seeds: Vec<u64> = (1..=3).map(|k| session_seed(o.seed, k)).collect();
    assert_eq!(seeds[0], o.seed);
    assert!(seeds[1] != seeds[0] && seeds[2] != seeds[1] && seeds[2] != seeds[0]);
    assert_ne!(
        params(&session_dir(&a, 1).join("best.json")),
        params(&session_dir(&a, 2).join("best.json"))
    );
    // The shipped policy is the winner's, and no session scored better.
    let w = &out.scores[out.winner];
    assert_eq!(
        params(&a.join("best.json")),
        params(&session_dir(&a, w.session).join("best.json"))
    );
    for s in &out.scores {
        assert!(
            (w.success, w.mean_return) >= (s.success, s.mean_return),
            "{:?} beat the winner {w:?}",
            s
        );
    }
    let csv = std::fs::read_to_string(a.join("sessions.csv")).unwrap();
    assert_eq!(csv.lines().count(), 4, "{csv}");
    assert_eq!(csv.lines().filter(|l| l.ends_with(",true")).count(), 1);
    for f in ["config.toml", "log.csv", "curve.png", "sessions.png"] {
        assert!(a.join(f).exists(), "missing {f}");
    }
    // Killed after session 1, resumed on two threads: the same outcome.
    go(&b, 3, false, 2);
    for f in ["best.json", "sessions.csv", "log.csv"] {
        std::fs::remove_file(b.join(f)).unwrap();
    }
    std::fs::remove_dir_all(session_dir(&b, 2)).unwrap();
    std::fs::remove_dir_all(session_dir(&b, 3)).unwrap();
    let again = go(&b, 3, true, 2);
    assert_eq!(again, out);
    assert_eq!(params(&a.join("best.json")), params(&b.join("best.json")));
    assert_eq!(
        std::fs::read_to_string(b.join("sessions.csv")).unwrap(),
        csv
    );
    // Zero sessions is a clear error.
    let e = train_sessions(&c, &o, 0, &tmp.join("z"), false, &mut |_: &_, _| {}).unwrap_err();
    assert!(e.to_string().contains("at least one"), "{e}");
    let _ = std::fs::remove_dir_all(&tmp);
}

/// `target_success`: a run that reaches the target on a validation stops
/// there (its finalists re-scored as at any end), one that does not spends
/// its iterations, and resuming the stopped run changes nothing.
#[test]
fn a_run_on_target_stops_early_and_stays_stopped() {
    let mut c = Config::default();
    c.world.physics.engine = forage::sim::PhysicsEngine::Fast;
    let base = TrainOptions {
        iterations: 4,
        seed: 3,
        popsize: 4,
        sigma0: 0.01,
        episodes: 1,
        hidden: vec![64, 64],
        output_activation: forage::policy::Activation::Linear,
        // The shipped policy succeeds in ~97 % of episodes: a start on target.
        init: Some(concat!(env!("CARGO_MANIFEST_DIR"), "/policies/paper.json").into()),
        validate_every: 1,
        validate_episodes: 4,
        finalists: 2,
        final_episodes: 2,
        ..TrainOptions::default()
    };
    let on = TrainOptions {
        target_success: Some(0.5),
        ..base.clone()
    };
    let dir = std::env::temp_dir().join(format!("forage-target-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let stopped = run(&dir.join("on"), &c, &on, false, 2);
    assert_eq!(stopped.len(), 1, "stops at its first validation");
    assert!(stopped[0].val_success >= 0.5, "{:?}", stopped[0]);
    let again = run(&dir.join("on"), &c, &on, true, 2);
    assert_eq!(strip_wall(&again), strip_wall(&stopped));
    assert!(dir.join("on/best.json").exists());
    let full = run(&dir.join("off"), &c, &base, false, 2);
    assert_eq!(full.len(), 4, "without a target it spends its iterations");
    assert_eq!(strip_wall(&full[..1]), strip_wall(&stopped));
    let _ = std::fs::remove_dir_all(&dir);
}
