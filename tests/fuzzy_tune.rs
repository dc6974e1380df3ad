//! `forage fuzzy tune` (issue #36): a frozen formation policy, the rule base's
//! numbers moved; the tuned FLL reads back and runs, the run does not depend on
//! the thread count, a resumed run is the uninterrupted one, and bad input is
//! a clear error.
#[path = "common/cli.rs"]
mod cli;
#[path = "common/fll.rs"]
mod fll;

use cli::{forage, ok, tmp};
use std::path::Path;
use std::process::Command;

/// A tiny tuning run of `iterations` generations into `dir` (resuming it).
fn tune(dir: &Path, iterations: &str, threads: &str) {
    ok(&[
        "fuzzy",
        "tune",
        "--steps",
        "40",
        "--iterations",
        iterations,
        "--popsize",
        "4",
        "--episodes",
        "2",
        "--validate-every",
        "2",
        "--validate-episodes",
        "3",
        "--sigma0",
        "0.1",
        "--threads",
        threads,
        "--resume",
        "--out",
        dir.to_str().unwrap(),
    ]);
}

fn read(dir: &Path, f: &str) -> String {
    std::fs::read_to_string(dir.join(f)).unwrap()
}

#[test]
fn a_tuned_rule_base_reads_back_runs_and_resumes_to_the_same_bytes() {
    let (a, b, c) = (tmp("a"), tmp("b"), tmp("c"));
    tune(&a, "3", "1");
    // The start is the paper's rule base; the tuned one differs in numbers only.
    let start = read(&a, "start.fll");
    let best = read(&a, "best.fll");
    assert_ne!(start, best);
    let words = |s: &str| fll::without_numbers(s, |l| !l.starts_with('#'));
    assert_eq!(words(&start), words(&best), "only numbers change");
    // It evaluates and drives a swarm.
    let grid = "left,front,right,dist,ang\n0.15,2,2,1,0.3\n4,4,4,0.1,-2\n";
    let mut child = Command::new(env!("CARGO_BIN_EXE_forage"))
        .args([
            "fuzzy",
            "eval",
            "--rules",
            a.join("best.fll").to_str().unwrap(),
        ])
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(grid.as_bytes())
        .unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8_lossy(&out.stdout).lines().count(), 3);
    ok(&[
        "eval",
        "--rules",
        a.join("best.fll").to_str().unwrap(),
        "--episodes",
        "2",
        "--steps",
        "20",
    ]);
    // Two threads, and a run stopped after 2 generations and resumed: the same files.
    tune(&b, "3", "2");
    tune(&c, "2", "2");
    tune(&c, "3", "1");
    for f in ["best.fll", "mean.fll", "start.fll"] {
        assert!(read(&a, f) == read(&b, f), "{f}: threads");
        assert!(read(&a, f) == read(&c, f), "{f}: resume");
    }
    let log = |d: &Path| -> Vec<String> {
        // Every column but the wall time.
        read(d, "log.csv")
            .lines()
            .map(|l| {
                let mut v: Vec<&str> = l.split(',').collect();
                v.remove(5);
                v.join(",")
            })
            .collect()
    };
    assert_eq!(log(&a), log(&c));
    for d in [a, b, c] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn bad_tuning_input_is_a_clear_error() {
    let d = tmp("bad");
    let o = d.to_str().unwrap();
    for (args, says) in [
        (vec!["--controller", "go-to-point"], "only the fuzzy layer"),
        (vec!["--sigma0", "0"], "--sigma0"),
        (vec!["--popsize", "1"], "--popsize"),
        (vec!["--contact-cost", "-1"], "--contact-cost"),
        (vec!["--policy", "no/such.json"], "no/such.json"),
        (vec!["--rules", "no/such.fll"], "no/such.fll"),
    ] {
        let mut all = vec!["fuzzy", "tune", "--iterations", "1", "--out", o];
        all.extend(args);
        let r = forage(&all);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{all:?}");
        assert!(err.contains(says), "{all:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
    let _ = std::fs::remove_dir_all(&d);
}

/// `--contact-cost`: touching is priced in the fitness (so a run differs from
/// the unpriced one from its first generation) and recorded in tune.json;
/// without it tune.json does not name it.
#[test]
fn a_contact_cost_changes_the_search_and_is_recorded() {
    let run = |dir: &Path, extra: &[&str]| {
        let mut args = vec![
            "fuzzy",
            "tune",
            "--steps",
            "60",
            "--iterations",
            "1",
            "--popsize",
            "4",
            "--episodes",
            "2",
            "--validate-every",
            "1",
            "--validate-episodes",
            "2",
            "--threads",
            "1",
            "--out",
            dir.to_str().unwrap(),
        ];
        args.extend(extra);
        ok(&args);
    };
    let (plain, priced) = (tmp("plain"), tmp("priced"));
    run(&plain, &[]);
    run(&priced, &["--contact-cost", "50"]);
    assert!(!read(&plain, "tune.json").contains("contact_cost"));
    assert!(read(&priced, "tune.json").contains("\"contact_cost\": 50"));
    let mean_reward = |d: &Path| {
        read(d, "log.csv")
            .lines()
            .nth(1)
            .unwrap()
            .split(',')
            .nth(1)
            .unwrap()
            .to_string()
    };
    assert_ne!(
        mean_reward(&plain),
        mean_reward(&priced),
        "the price of contact is in the fitness"
    );
    let _ = std::fs::remove_dir_all(&plain);
    let _ = std::fs::remove_dir_all(&priced);
}
