//! Sessions as jobs (issue #20): `forage train --session K` for every K, then
//! `forage select`, ships the same bytes as the in-process multi-session run.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn forage(args: &[String]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_forage"))
        .args(args)
        .output()
        .expect("forage runs")
}

fn ok(o: &Output, what: &str) -> String {
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{what}: {}{}",
        out,
        String::from_utf8_lossy(&o.stderr)
    );
    out
}

fn err(o: &Output) -> String {
    assert!(!o.status.success(), "expected a failure");
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A 3-session CMA-ES run small enough for a test, into `out`, with `extra`.
fn train(out: &Path, threads: &str, extra: &[&str]) -> Output {
    let seed = if extra.contains(&"--seed") {
        &[][..]
    } else {
        &["--seed", "7"][..]
    };
    let mut args: Vec<String> = ["train"]
        .iter()
        .chain(seed)
        .chain(&[
            "--sessions",
            "3",
            "--iterations",
            "3",
            "--episodes",
            "1",
            "--popsize",
            "4",
            "--steps",
            "30",
            "--hidden",
            "4",
            "--validate-every",
            "2",
            "--validate-episodes",
            "2",
            "--final-episodes",
            "4",
            "--threads",
            threads,
            "--out",
        ])
        .map(|s| s.to_string())
        .collect();
    args.push(out.display().to_string());
    args.extend(extra.iter().map(|s| s.to_string()));
    forage(&args)
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn sessions_as_jobs_then_select_ship_the_in_process_bytes() {
    let tmp = std::env::temp_dir().join(format!("forage-jobs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&tmp);
    let (whole, jobs) = (tmp.join("whole"), tmp.join("jobs"));
    ok(&train(&whole, "1", &[]), "in-process run");
    // Sessions in another order, on another thread count, as separate processes.
    let o = forage(&["select".into(), jobs.display().to_string()]);
    assert!(err(&o).contains("not a multi-session run folder"));
    for k in ["3", "1"] {
        let out = ok(&train(&jobs, "2", &["--session", k]), "a session job");
        assert!(out.contains("forage select"), "{out}");
    }
    // Selecting before every session has run is refused, naming the missing one.
    let e = err(&forage(&["select".into(), jobs.display().to_string()]));
    assert!(e.contains("session 2 of 3 has not started"), "{e}");
    // A job of another run (another seed) in the same folder is refused.
    let e = err(&train(&jobs, "2", &["--session", "2", "--seed", "8"]));
    assert!(e.contains("jobs.json"), "{e}");
    let e = err(&train(&jobs, "2", &["--session", "4"]));
    assert!(e.contains("expected 1..=3"), "{e}");
    ok(&train(&jobs, "1", &["--session", "2"]), "session 2");
    let out = ok(
        &forage(&["select".into(), jobs.display().to_string()]),
        "select",
    );
    assert!(out.contains("<- best.json"), "{out}");
    for f in ["best.json", "sessions.csv", "config.toml"] {
        assert_eq!(read(whole.join(f)), read(jobs.join(f)), "{f}");
    }
    // The logs differ only in wall times; the winner's is copied alike.
    let strip = |p: PathBuf| -> Vec<String> {
        String::from_utf8(read(p))
            .unwrap()
            .lines()
            .map(|l| {
                let mut f: Vec<&str> = l.split(',').collect();
                f.remove(5); // wall_seconds
                f.join(",")
            })
            .collect()
    };
    assert_eq!(strip(whole.join("log.csv")), strip(jobs.join("log.csv")));
    // `forage select` also re-selects an in-process run folder (no jobs.json).
    std::fs::remove_file(whole.join("best.json")).unwrap();
    ok(
        &forage(&["select".into(), whole.display().to_string()]),
        "select in-process",
    );
    assert_eq!(read(whole.join("best.json")), read(jobs.join("best.json")));
    let _ = std::fs::remove_dir_all(&tmp);
}
