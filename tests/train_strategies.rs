//! The evolution strategies of issue #17 (OpenAI-ES, PGPE, sep-CMA-ES) and
//! SNES (issue #32) in the training loop: a killed run (a panic in-process, or `kill -9` of the
//! binary) resumes to the same policy, whatever the thread count, with each
//! variance-control option.
mod common;
use common::{strip_wall, tiny_options};
use std::path::Path;
use std::process::{Command, Stdio};

use forage::config::Config;
use forage::policy::PolicyFile;
use forage::train::{algorithm, train, Covariance, LogRow, TrainOptions};

fn tiny(algo: &str) -> (Config, TrainOptions) {
    let (c, o) = tiny_options(TrainOptions::defaults(algorithm(algo)));
    let o = TrainOptions {
        iterations: 4,
        seed: 5,
        popsize: 6,
        sigma0: 0.1,
        keep_checkpoints: true,
        ..o
    };
    (c, o)
}

fn run_on(threads: usize, f: impl FnOnce() -> Vec<LogRow> + Send) -> Vec<LogRow> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn params(p: &Path) -> Vec<f64> {
    PolicyFile::load(p).unwrap().params
}

#[test]
fn every_strategy_resumes_exactly_whatever_the_thread_count() {
    let tmp = std::env::temp_dir().join(format!("forage-strategies-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let variants: Vec<(&str, TrainOptions)> = vec![
        ("es", tiny("es").1),
        (
            "es-own-episodes",
            TrainOptions {
                crn: false,
                ..tiny("es").1
            },
        ),
        (
            "pgpe-own-per-candidate",
            TrainOptions {
                crn: false,
                pair_episodes: false,
                reevaluate: true,
                ..tiny("pgpe").1
            },
        ),
        (
            "sepcma-linear",
            TrainOptions {
                cma: Covariance::Sep,
                reevaluate: true,
                output_activation: forage::policy::Activation::Linear,
                ..tiny("sepcma").1
            },
        ),
        (
            "sepcma-tanh",
            TrainOptions {
                cma: Covariance::Sep,
                output_activation: forage::policy::Activation::Tanh,
                ..tiny("sepcma").1
            },
        ),
        // SNES (issue #32): not mirrored, each candidate on episodes of its own.
        (
            "snes-own-episodes",
            TrainOptions {
                crn: false,
                ..tiny("snes").1
            },
        ),
        ("snes", tiny("snes").1),
    ];
    let c = tiny("es").0;
    let mut means = Vec::new();
    for (name, o) in &variants {
        let (a, b) = (tmp.join(name).join("a"), tmp.join(name).join("b"));
        let la = run_on(1, || train(&c, o, &a, false, &mut |_: &_, _| {}).unwrap());
        let killed = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run_on(2, || {
                train(&c, o, &b, false, &mut |_: &_, it| {
                    assert!(it < 3, "killed after iteration {it}");
                })
                .unwrap()
            })
        }));
        assert!(killed.is_err(), "{name}");
        let lb = run_on(2, || train(&c, o, &b, true, &mut |_: &_, _| {}).unwrap());
        assert_eq!(la.len(), 4, "{name}");
        assert_eq!(strip_wall(&la), strip_wall(&lb), "{name}");
        for f in ["best.json", "mean.json"] {
            assert_eq!(params(&a.join(f)), params(&b.join(f)), "{name}: {f}");
        }
        // The shipped network has the run's output activation.
        let net = PolicyFile::load(a.join("best.json"))
            .unwrap()
            .mlp()
            .unwrap();
        assert_eq!(
            net.activations(),
            o.network(forage::driver::policy_io(&c)).activations(),
            "{name}"
        );
        let start = {
            let mut m = o.network(forage::driver::policy_io(&c));
            m.init(o.seed);
            m.flat().to_vec()
        };
        let mean = params(&a.join("mean.json"));
        assert_ne!(mean, start, "{name}: the mean moved");
        let meta: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(a.join("best.json")).unwrap()).unwrap();
        let label = meta["metadata"]["algorithm"].as_str().unwrap().to_string();
        assert!(!label.is_empty());
        means.push(mean);
    }
    // Common random numbers or not change the run.
    assert_ne!(means[0], means[1]);
    let _ = std::fs::remove_dir_all(&tmp);
}

/// The options of a binary run of `algo` long enough to be killed midway.
fn cli_args(algo: &str, out: &Path, threads: &str) -> Vec<String> {
    [
        "train",
        "--algo",
        algo,
        "--engine",
        "fast",
        "--seed",
        "3",
        "--iterations",
        "12",
        "--popsize",
        "16",
        "--episodes",
        "1",
        "--steps",
        "120",
        "--hidden",
        "6",
        "--validate-every",
        "3",
        "--validate-episodes",
        "2",
        "--final-episodes",
        "2",
        "--threads",
        threads,
        "--out",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(std::iter::once(out.display().to_string()))
    .collect()
}

/// `iterations_done` of a run folder's checkpoint, if there is one yet.
fn iterations_done(out: &Path) -> Option<u64> {
    let text = std::fs::read_to_string(out.join("checkpoint.json")).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v["iterations_done"].as_u64()
}

fn log_without_wall(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out.join("log.csv")).unwrap();
    text.lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.remove(5); // wall_seconds
            f.join(",")
        })
        .collect()
}

#[test]
fn kill_9_then_resume_ends_with_the_same_policy() {
    let bin = env!("CARGO_BIN_EXE_forage");
    let tmp = std::env::temp_dir().join(format!("forage-kill9-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    for algo in ["es", "pgpe", "sepcma", "snes"] {
        let (a, b) = (tmp.join(algo).join("a"), tmp.join(algo).join("b"));
        let ok = Command::new(bin)
            .args(cli_args(algo, &a, "1"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .unwrap();
        assert!(ok.success(), "{algo}: the uninterrupted run failed");
        let mut child = Command::new(bin)
            .args(cli_args(algo, &b, "2"))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let t0 = std::time::Instant::now();
        while iterations_done(&b).unwrap_or(0) < 2 {
            assert!(t0.elapsed().as_secs() < 120, "{algo}: no checkpoint");
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        child.kill().unwrap(); // SIGKILL on unix
        child.wait().unwrap();
        let at = iterations_done(&b).unwrap();
        assert!(at < 12, "{algo}: finished ({at}) before it was killed");
        let mut args = cli_args(algo, &b, "2");
        args.push("--resume".into());
        let o = Command::new(bin).args(&args).output().unwrap();
        assert!(
            o.status.success(),
            "{algo}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        for f in ["best.json", "mean.json"] {
            assert_eq!(params(&a.join(f)), params(&b.join(f)), "{algo}: {f}");
        }
        assert_eq!(log_without_wall(&a), log_without_wall(&b), "{algo}");
        // A finished run deletes its optimiser state.
        let left: Vec<String> = std::fs::read_dir(&b)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("checkpoint-") || n.starts_with("eigenbasis-"))
            .collect();
        assert!(left.is_empty(), "{algo}: {left:?}");
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
