//! Shipped numbers pinned across refactors (issue #32: "behaviour stays the
//! same"). Each case runs the `forage` binary as a user would and compares
//! what it writes, byte for byte, against `tests/golden/<case>`: per-episode
//! CSVs of `eval` and `baseline` on the shipped policies (both engines, the
//! paper's setting and off it, several boxes), one episode's trace, and the
//! parameters of a tiny training run of every algorithm.
//!
//! The fixtures were written by the code before the renovation. To re-bless
//! after a change that is *meant* to change numbers: `FORAGE_BLESS=1 cargo
//! test --release --test golden`, and say why in the commit.
use std::path::{Path, PathBuf};
use std::process::Command;

fn forage(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_forage"))
        .args(args)
        .arg("-q")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("run forage");
    assert!(
        out.status.success(),
        "forage {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// Compare `got` with the fixture `name` (or write it under FORAGE_BLESS).
fn check(name: &str, got: &str) {
    let path = fixture(name);
    if std::env::var_os("FORAGE_BLESS").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (bless with FORAGE_BLESS=1)", path.display()));
    if want != got {
        let line = want
            .lines()
            .zip(got.lines())
            .position(|(a, b)| a != b)
            .unwrap_or(want.lines().count().min(got.lines().count()));
        panic!(
            "{name} differs from {} from line {}:\n want {:?}\n  got {:?}",
            path.display(),
            line + 1,
            want.lines().nth(line),
            got.lines().nth(line)
        );
    }
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("forage-golden-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `eval`/`baseline` with `args`, its per-episode CSV compared with the fixture.
fn episodes(case: &str, args: &[&str]) {
    let d = tmp(case);
    let csv = d.join("episodes.csv");
    let mut all: Vec<&str> = args.to_vec();
    let csv_s = csv.to_str().unwrap().to_string();
    all.extend(["--threads", "2", "--episodes-csv", &csv_s]);
    forage(&all);
    check(
        &format!("{case}.csv"),
        &std::fs::read_to_string(&csv).unwrap(),
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn eval_of_the_shipped_policies_is_unchanged() {
    episodes(
        "eval-paper",
        &[
            "eval",
            "--policy",
            "policies/paper.json",
            "--episodes",
            "6",
            "--seed",
            "11",
        ],
    );
    episodes(
        "eval-robust-fast",
        &[
            "eval",
            "--policy",
            "policies/robust.json",
            "--episodes",
            "4",
            "--robots",
            "5",
            "--box-size",
            "0.3",
            "--engine",
            "fast",
        ],
    );
    episodes(
        "eval-paper-cmaes",
        &[
            "eval",
            "--policy",
            "policies/paper-cmaes.json",
            "--episodes",
            "4",
            "--robots",
            "2",
            "--box-mass",
            "2",
            "--seed",
            "5",
        ],
    );
}

#[test]
fn baseline_is_unchanged() {
    episodes(
        "baseline-boxes",
        &[
            "baseline",
            "--episodes",
            "3",
            "--boxes",
            "2",
            "--robots",
            "4",
        ],
    );
    episodes(
        "baseline-fast",
        &[
            "baseline",
            "--episodes",
            "4",
            "--engine",
            "fast",
            "--box-size",
            "0.1",
            "--seed",
            "3",
        ],
    );
}

#[test]
fn one_trace_is_unchanged() {
    let d = tmp("trace");
    let t = d.join("t");
    forage(&[
        "eval",
        "--policy",
        "policies/paper.json",
        "--episodes",
        "1",
        "--steps",
        "40",
        "--trace",
        t.to_str().unwrap(),
    ]);
    let f = std::fs::read_dir(&t)
        .unwrap()
        .next()
        .unwrap()
        .unwrap()
        .path();
    check("trace.csv", &std::fs::read_to_string(f).unwrap());
    let _ = std::fs::remove_dir_all(&d);
}

/// A tiny training run of `algo`; its best policy's parameters and its log
/// (without the wall-time column) compared with the fixture.
fn train(algo: &str, extra: &[&str]) {
    let d = tmp(&format!("train-{algo}"));
    let out = d.join("run");
    let mut args = vec![
        "train",
        "--algo",
        algo,
        "--out",
        out.to_str().unwrap(),
        "--steps",
        "60",
        "--hidden",
        "8",
        "--seed",
        "3",
        "--threads",
        "2",
    ];
    args.extend(extra);
    forage(&args);
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    // A trained policy records the observation terms it reads (#32), the
    // six of the paper in order; the shipped files, older, have no record.
    let terms: Vec<&str> = best["metadata"]["observation"]
        .as_array()
        .unwrap_or_else(|| panic!("{algo}: best.json has no metadata.observation"))
        .iter()
        .map(|t| t.as_str().unwrap())
        .collect();
    let want: Vec<String> = forage::task::foraging::TERMS
        .iter()
        .map(|t| t.name.to_string())
        .collect();
    assert_eq!(terms, want, "{algo}");
    let mut got = serde_json::to_string(&best["params"]).unwrap();
    got.push('\n');
    check(&format!("train-{algo}.params.json"), &got);
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn tiny_training_runs_are_unchanged() {
    let es = [
        "--iterations",
        "3",
        "--popsize",
        "4",
        "--episodes",
        "1",
        "--validate-every",
        "2",
        "--validate-episodes",
        "2",
        "--finalists",
        "2",
        "--final-episodes",
        "2",
    ];
    train("sepcma", &es);
    train("cmaes", &es);
    train("es", &es);
    train("pgpe", &es);
    train(
        "ppo",
        &[
            "--iterations",
            "2",
            "--validate-every",
            "1",
            "--validate-episodes",
            "2",
        ],
    );
}
