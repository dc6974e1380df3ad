//! Defects found by using the binary as a new user would (issue #22): each test
//! runs `forage` itself and checks what a user sees.
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// A fresh scratch folder for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("forage-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run the binary with `args` (and `stdin` as its input).
fn forage(args: &[&str], stdin: &str) -> Output {
    use std::io::Write;
    let mut child = Command::new(env!("CARGO_BIN_EXE_forage"))
        .args(args)
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("forage runs");
    // A command that refuses its input may exit before reading it all.
    let _ = child.stdin.take().unwrap().write_all(stdin.as_bytes());
    child.wait_with_output().unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A training run small enough for a test: by default 2 sessions of 2
/// iterations, fewer than the default --validate-every (10). `extra` flags
/// replace these defaults.
fn tiny_train(out: &Path, extra: &[&str]) -> Output {
    let out = out.display().to_string();
    let mut args = vec!["train", "--seed", "99"];
    for (flag, default) in [("--iterations", "2"), ("--sessions", "2")] {
        if !extra.contains(&flag) {
            args.extend([flag, default]);
        }
    }
    args.extend([
        "--episodes",
        "1",
        "--popsize",
        "4",
        "--steps",
        "20",
        "--hidden",
        "4",
        "--validate-episodes",
        "2",
        "--final-episodes",
        "2",
        "--threads",
        "1",
        "--out",
        &out,
    ]);
    args.extend_from_slice(extra);
    forage(&args, "")
}

#[test]
fn a_run_shorter_than_one_validation_period_still_ships_a_policy() {
    let dir = scratch("short-train");
    let out = dir.join("run");
    let o = tiny_train(&out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in ["best.json", "session-1/best.json", "session-2/best.json"] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    // The shipped policy is a validated one (the extra last-iteration validation).
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("best.json")).unwrap()).unwrap();
    assert_eq!(best["metadata"]["iteration"], 2, "{best}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The optimiser state files under `dir` (any depth), sorted.
fn cma_files(dir: &Path) -> Vec<String> {
    let mut found = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                todo.push(p);
            } else if p.extension().is_some_and(|x| x == "cma") {
                found.push(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    found.sort();
    found
}

#[test]
fn a_finished_run_deletes_its_optimiser_state_unless_asked_to_keep_it() {
    let dir = scratch("checkpoints");
    let (plain, kept) = (dir.join("plain"), dir.join("kept"));
    // Full CMA-ES: the strategy with an eigenbasis file beside its checkpoint.
    let tiny_train = |out: &Path, extra: &[&str]| {
        let mut args = vec!["--algo", "cmaes"];
        args.extend_from_slice(extra);
        tiny_train(out, &args)
    };
    let o = tiny_train(&plain, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(cma_files(&plain), Vec::<String>::new());
    // Resuming the finished run is a no-op that succeeds…
    let o = tiny_train(&plain, &["--resume"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // …but it cannot be extended any more, and says why.
    let o = tiny_train(&plain, &["--resume", "--iterations", "3"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("--keep-checkpoints") && e.contains("session-1"),
        "{e}"
    );

    let o = tiny_train(&kept, &["--keep-checkpoints"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let files = cma_files(&kept);
    for k in 1..=2 {
        let ck = |prefix: &str| {
            files
                .iter()
                .any(|f| f.starts_with(&format!("session-{k}/{prefix}")))
        };
        assert!(ck("checkpoint-") && ck("eigenbasis-"), "{files:?}");
    }
    // Kept state extends the run.
    let o = tiny_train(&kept, &["--resume", "--iterations", "3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let log = std::fs::read_to_string(kept.join("session-1/log.csv")).unwrap();
    assert_eq!(log.lines().count(), 4, "{log}");
    // That resume did not ask to keep them: now they are gone too.
    assert_eq!(cma_files(&kept), Vec::<String>::new());
    let _ = std::fs::remove_dir_all(&dir);
}

/// How often `needle` occurs in `hay`.
fn count(hay: &str, needle: &str) -> usize {
    hay.matches(needle).count()
}

#[test]
fn a_missing_file_is_reported_once_with_its_os_error() {
    let dir = scratch("missing");
    let gone = |name: &str| dir.join(name).display().to_string();
    let (policy, config, rules) = (gone("no.json"), gone("no.toml"), gone("no.fll"));
    for args in [
        vec!["eval", "--policy", &policy, "--episodes", "1"],
        vec!["eval", "--config", &config, "--episodes", "1"],
        vec!["fuzzy", "eval", "--rules", &rules],
        vec![
            "train",
            "--init",
            &policy,
            "--iterations",
            "1",
            "--sessions",
            "1",
        ],
    ] {
        let out = dir.join("run").display().to_string();
        let mut a = args.clone();
        if a[0] == "train" {
            a.extend(["--out", &out]);
        }
        let o = forage(&a, "");
        let e = stderr(&o);
        assert!(!o.status.success(), "{args:?}");
        assert_eq!(count(&e, "No such file or directory"), 1, "{args:?}: {e}");
        assert!(
            e.contains("no."),
            "{args:?}: the message names the file: {e}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_optimiser_checkpoint_is_reported_once() {
    let dir = scratch("missing-cma");
    let out = dir.join("run");
    let o = tiny_train(&out, &["--sessions", "1", "--keep-checkpoints"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in std::fs::read_dir(&out).unwrap().flatten() {
        if f.file_name().to_string_lossy().starts_with("checkpoint-") {
            std::fs::remove_file(f.path()).unwrap();
        }
    }
    let o = tiny_train(&out, &["--sessions", "1", "--resume", "--iterations", "3"]);
    let e = stderr(&o);
    assert!(!o.status.success());
    assert_eq!(count(&e, "No such file or directory"), 1, "{e}");
    assert_eq!(count(&e, "checkpoint-00002.cma"), 1, "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every error type of the crates: a message either includes the lower error's
/// text or exposes it as `source()`, never both (`{:#}` prints both).
#[test]
fn no_error_repeats_its_source() {
    use std::error::Error;
    let io = || std::io::Error::from(std::io::ErrorKind::NotFound);
    let json = || serde_json::from_str::<serde_json::Value>("{").unwrap_err();
    let policy_io = forage::policy::PolicyError::Io {
        path: "p.json".into(),
        error: io(),
    };
    let errors: Vec<Box<dyn Error>> = vec![
        Box::new(forage::policy::PolicyError::Io {
            path: "p.json".into(),
            error: io(),
        }),
        Box::new(forage::policy::PolicyError::Json {
            path: "p.json".into(),
            error: json(),
        }),
        Box::new(forage::learn::cmaes::CmaError::Io {
            path: "c.cma".into(),
            error: io(),
        }),
        Box::new(forage_env::EnvError::Policy(policy_io)),
        Box::new(forage_env::EnvError::Read {
            what: "cannot read config".into(),
            path: "c.toml".into(),
            error: io(),
        }),
        Box::new(forage::config::Config::from_toml_str("x = ", "c.toml").unwrap_err()),
        Box::new(forage_env::EnvError::Invalid("x".into()).context("c.toml")),
    ];
    for e in &errors {
        let mut level: &dyn Error = e.as_ref();
        while let Some(s) = level.source() {
            assert!(
                !level.to_string().contains(&s.to_string()),
                "{e:?}: `{level}` repeats its source `{s}`"
            );
            level = s;
        }
    }
}

/// The shipped rule base.
fn paper_rules() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("rules/paper.fll")).unwrap()
}

const HEADER: &str = "left,front,right,dist,ang\n";

#[test]
fn an_empty_rule_file_names_the_file_and_what_is_missing() {
    let dir = scratch("empty-fll");
    let empty = dir.join("empty.fll");
    std::fs::write(&empty, "").unwrap();
    let p = empty.display().to_string();
    let o = forage(
        &["fuzzy", "eval", "--rules", &p],
        &format!("{HEADER}1,1,1,1,0\n"),
    );
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(e.contains(&p), "{e}");
    for missing in ["no input variables", "no output variables", "no rules"] {
        assert!(e.contains(missing), "{e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_truncated_rule_file_is_refused_not_evaluated() {
    let dir = scratch("cut-fll");
    let text = paper_rules();
    let file = dir.join("cut.fll");
    let p = file.display().to_string();
    // Inside the vtrans output (the cut), and at two thirds of the lines
    // (inside vrot): both before the rule block.
    let in_vtrans = text.find("  term: low Constant").unwrap();
    let lines: Vec<&str> = text.split_inclusive('\n').collect();
    let two_thirds: usize = lines[..lines.len() * 2 / 3].iter().map(|l| l.len()).sum();
    for cut in [in_vtrans, two_thirds] {
        assert!(!text[..cut].contains("RuleBlock:"));
        std::fs::write(&file, &text[..cut]).unwrap();
        let o = forage(
            &["fuzzy", "eval", "--rules", &p],
            &format!("{HEADER}1,1,1,1,0\n"),
        );
        let e = stderr(&o);
        assert!(
            !o.status.success(),
            "evaluated: {}",
            String::from_utf8_lossy(&o.stdout)
        );
        assert!(e.contains(&p) && e.contains("no rules"), "{e}");
        // The controller loader refuses it too, naming the file.
        let o = forage(&["eval", "--rules", &p, "--episodes", "1"], "");
        let e = stderr(&o);
        assert!(!o.status.success());
        assert!(e.contains(&p) && e.contains("no rules"), "{e}");
    }
    // An output that no rule sets: drop the vtrans rules from the full file.
    let no_vtrans: String = text
        .lines()
        .filter(|l| !(l.contains("rule:") && l.contains("then vtrans")))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&file, no_vtrans).unwrap();
    let o = forage(
        &["fuzzy", "eval", "--rules", &p],
        &format!("{HEADER}1,1,1,1,0\n"),
    );
    let e = stderr(&o);
    assert!(!o.status.success());
    assert!(
        e.contains(&p) && e.contains("no rule sets output variable 'vtrans'"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_shipped_rules_still_load_and_evaluate() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("rules/paper.fll");
    let o = forage(
        &["fuzzy", "eval", "--rules", &p.display().to_string()],
        &format!("{HEADER}1,1,1,1,0\n"),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(out.lines().count(), 2, "{out}");
}

#[test]
fn a_nan_input_is_refused_with_its_row_and_column_unless_allowed() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("rules/paper.fll")
        .display()
        .to_string();
    let rows = format!("{HEADER}1,1,1,1,0\n1,1,1,nan,0\n");
    let o = forage(&["fuzzy", "eval", "--rules", &p], &rows);
    let e = stderr(&o);
    assert!(
        !o.status.success(),
        "evaluated: {}",
        String::from_utf8_lossy(&o.stdout)
    );
    assert!(e.contains("row 2") && e.contains("column 'dist'"), "{e}");
    let o = forage(&["fuzzy", "eval", "--rules", &p, "--allow-nan"], &rows);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 3);
}

/// `eval --json` names its inputs, gives the Wilson interval, and writes null
/// (not 0) for figures that do not exist (#21).
#[test]
fn eval_json_names_its_inputs_and_uses_null_for_missing_figures() {
    // 5 macro steps: no episode can deliver its box.
    let o = forage(
        &[
            "eval",
            "--episodes",
            "3",
            "--steps",
            "5",
            "--seed",
            "7",
            "--json",
        ],
        "",
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["successes"], 0);
    assert!(v["mean_success_steps"].is_null(), "{v}");
    assert!(v["fail_distance_mean_cm"].as_f64().unwrap() > 0.0);
    let ci = v["success_ci95"].as_array().unwrap();
    assert_eq!(ci[0], 0.0);
    assert!((ci[1].as_f64().unwrap() - 0.5615).abs() < 1e-3, "{v}");
    let i = &v["inputs"];
    assert_eq!(i["policy"], "policies/paper.json");
    assert!(i["config"].is_null());
    assert_eq!(
        (i["seed"].as_u64(), i["episodes"].as_u64()),
        (Some(7), Some(3))
    );
    assert_eq!(i["max_steps"], 5);
    assert!(i["git_commit"].as_str().is_some_and(|c| !c.is_empty()));
    assert!(i["wall_time_s"].as_f64().unwrap() > 0.0);
}

/// Issue #21: a training under nohup or SLURM (stderr not a terminal, as
/// here) prints one plain progress line per `--progress-every` iterations and
/// at the end; `-q` prints none, `-v` adds a debug line per iteration.
#[test]
fn training_prints_plain_progress_lines_when_stderr_is_not_a_terminal() {
    let dir = scratch("progress-lines");
    let run = |name: &str, extra: &[&str]| {
        let mut args = vec!["--iterations", "4", "--sessions", "1"];
        args.extend_from_slice(extra);
        let o = tiny_train(&dir.join(name), &args);
        assert!(o.status.success(), "{}", stderr(&o));
        o
    };
    let o = run("default", &["--progress-every", "2"]);
    let e = stderr(&o);
    let lines: Vec<&str> = e.lines().filter(|l| l.starts_with("train ")).collect();
    assert_eq!(lines.len(), 2, "{e}");
    assert!(
        lines[0].starts_with("train 2/4: session 1/1: reward mean "),
        "{e}"
    );
    assert!(
        lines[1].starts_with("train 4/4: ") && lines[1].ends_with(" s elapsed)"),
        "{e}"
    );
    assert!(!e.contains("iteration 1:"), "debug lines without -v: {e}");

    let q = run("quiet", &["--progress-every", "1", "-q"]);
    assert_eq!(stderr(&q), "", "-q printed on stderr");
    // The report on stdout is the same with and without -q.
    assert!(String::from_utf8_lossy(&q.stdout).contains("best.json"));

    let v = run("verbose", &["--progress-every", "0", "-v"]);
    let e = stderr(&v);
    let debug = e.lines().filter(|l| l.contains(": iteration ")).count();
    assert_eq!(debug, 4, "{e}");
    assert_eq!(
        e.lines().filter(|l| l.starts_with("train ")).count(),
        1,
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue #21: an installed `forage` runs its main job from any folder: outside
/// a checkout, `eval` and `export` without `--policy` use the built-in copy of
/// policies/paper.json, and say so.
#[test]
fn eval_and_export_run_from_a_folder_without_the_checkout() {
    let dir = scratch("any-folder");
    let run = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_forage"))
            .args(args)
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let out = run(&["eval", "--episodes", "2", "--threads", "1"]);
    assert!(
        out.contains("policy             policies/paper.json (built in)"),
        "{out}"
    );
    let out = run(&["export", "--onnx", "p.onnx"]);
    assert!(out.contains("policies/paper.json (built in)"), "{out}");
    // The built-in copy is the checkout's file: the same export, byte for byte.
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("policies/paper.json");
    let shipped = shipped.display().to_string();
    run(&["export", "--policy", &shipped, "--onnx", "q.onnx"]);
    assert_eq!(
        std::fs::read(dir.join("p.onnx")).unwrap(),
        std::fs::read(dir.join("q.onnx")).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `forage sim --stress --engine fast` checks the fast engine (not the config's
/// default rapier) and says which engine it ran.
#[test]
fn stress_runs_on_the_engine_asked_for() {
    for engine in ["rapier", "fast"] {
        let o = forage(
            &[
                "sim", "--stress", "--steps", "3000", "--engine", engine, "-q",
            ],
            "",
        );
        assert!(o.status.success(), "{engine}: {}", stderr(&o));
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            text.contains(&format!("{engine} engine")) && text.contains("no violation"),
            "{engine}: {text}"
        );
    }
}
