//! kill -9 at an arbitrary instant (issue #38): `forage train`, `forage sweep`
//! and `forage paper` are each killed at random moments of their run — inside
//! a checkpoint write, between a log line and its checkpoint, during the
//! finalists' re-validation, while a figure is drawn — and then run again as a
//! user would (train with `--resume`, the others the same command). Every
//! file must then be byte for byte what an undisturbed run wrote, except the
//! wall-clock figures (any CSV column, JSON key or Markdown line naming
//! "wall", and `forage paper`'s stage-time table), which no two runs share.
//!
//! `FORAGE_KILLS` kills per command (5 by default, the CI's run);
//! `FORAGE_KILLS=50 cargo test --release --test kill_anywhere -- --nocapture`
//! is the long run (docs/RELIABILITY.md).
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// One command under test: its arguments for an output folder, and the extra
/// flags of its re-run after a kill.
struct Job {
    name: &'static str,
    args: fn(&Path) -> Vec<String>,
    rerun: &'static [&'static str],
}

fn strings(v: &[&str], out: &Path) -> Vec<String> {
    let mut a: Vec<String> = v.iter().map(|s| s.to_string()).collect();
    a.extend(["--out".to_string(), out.display().to_string()]);
    a
}

const JOBS: [Job; 3] = [
    Job {
        name: "train",
        args: |out| {
            strings(
                &[
                    "train",
                    "-q",
                    "--seed",
                    "99",
                    "--iterations",
                    "40",
                    "--sessions",
                    "2",
                    "--episodes",
                    "1",
                    "--popsize",
                    "4",
                    "--steps",
                    "40",
                    "--hidden",
                    "4",
                    "--validate-episodes",
                    "2",
                    "--final-episodes",
                    "2",
                    "--threads",
                    "1",
                ],
                out,
            )
        },
        rerun: &["--resume"],
    },
    Job {
        name: "sweep",
        args: |out| {
            strings(
                &[
                    "sweep",
                    "-q",
                    "--param",
                    "robots",
                    "--policy",
                    "policies/paper.json",
                    "--episodes",
                    "2",
                    "--steps",
                    "100",
                    "--threads",
                    "1",
                ],
                out,
            )
        },
        rerun: &[],
    },
    Job {
        name: "paper",
        args: |out| {
            strings(
                &[
                    "paper",
                    "-q",
                    "--episodes",
                    "1",
                    "--steps",
                    "100",
                    "--threads",
                    "1",
                ],
                out,
            )
        },
        rerun: &[],
    },
];

fn forage() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_forage"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped());
    c
}

/// Run to the end; panics with its stderr if it fails.
fn run(args: &[String]) -> Duration {
    let t0 = Instant::now();
    let o = forage().args(args).output().expect("forage runs");
    assert!(
        o.status.success(),
        "forage {args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    t0.elapsed()
}

/// Start, SIGKILL after `after`; whether it was still running when killed.
fn run_and_kill(args: &[String], after: Duration) -> bool {
    let mut child = forage().args(args).spawn().expect("forage starts");
    std::thread::sleep(after);
    let running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    let _ = child.wait();
    running
}

/// `bytes` without their wall-clock figures (see the file's doc).
fn normalise(rel: &str, bytes: Vec<u8>) -> Vec<u8> {
    let Ok(text) = String::from_utf8(bytes.clone()) else {
        return bytes;
    };
    if rel.ends_with(".csv") {
        let mut lines = text.lines();
        let Some(head) = lines.next() else {
            return bytes;
        };
        let keep: Vec<bool> = head.split(',').map(|c| !c.contains("wall")).collect();
        let pick = |l: &str| {
            l.split(',')
                .zip(&keep)
                .filter(|(_, k)| **k)
                .map(|(c, _)| c)
                .collect::<Vec<_>>()
                .join(",")
        };
        let mut out: Vec<String> = vec![pick(head)];
        out.extend(lines.map(pick));
        return out.join("\n").into_bytes();
    }
    if rel.ends_with(".json") {
        fn strip(v: &mut serde_json::Value) {
            match v {
                serde_json::Value::Object(m) => {
                    m.retain(|k, _| !k.contains("wall"));
                    m.values_mut().for_each(strip);
                }
                serde_json::Value::Array(a) => a.iter_mut().for_each(strip),
                _ => {}
            }
        }
        if let Ok(mut v) = serde_json::from_str::<serde_json::Value>(&text) {
            strip(&mut v);
            return v.to_string().into_bytes();
        }
        return bytes;
    }
    if rel.ends_with(".md") {
        let mut out = Vec::new();
        let mut stage_table = false;
        for l in text.lines() {
            if l.starts_with("| stage |") {
                stage_table = true;
            } else if !l.starts_with('|') {
                stage_table = false;
            }
            if !stage_table && !l.contains("wall") {
                out.push(l);
            }
        }
        return out.join("\n").into_bytes();
    }
    bytes
}

/// Every file under `dir` (relative path → normalised bytes), and the hidden
/// ones apart: a kill inside an atomic write leaves its temporary file.
fn snapshot(dir: &Path) -> (BTreeMap<String, Vec<u8>>, Vec<String>) {
    let (mut files, mut hidden) = (BTreeMap::new(), Vec::new());
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().display().to_string();
            if p.is_dir() {
                stack.push(p);
            } else if e.file_name().to_string_lossy().starts_with('.') {
                hidden.push(rel);
            } else {
                let bytes = std::fs::read(&p).unwrap();
                files.insert(rel.clone(), normalise(&rel, bytes));
            }
        }
    }
    (files, hidden)
}

/// A small deterministic generator for the kill instants (splitmix64).
fn uniform(state: &mut u64) -> f64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
}

fn kills() -> usize {
    std::env::var("FORAGE_KILLS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5)
}

fn killed_anywhere(job: &Job) {
    let dir: PathBuf =
        std::env::temp_dir().join(format!("forage-kill-{}-{}", job.name, std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    // One path for every run, so that nothing but the kill differs.
    let out = dir.join("run");
    let args = (job.args)(&out);
    let full = run(&args);
    let (want, _) = snapshot(&out);
    assert!(
        !want.is_empty(),
        "{}: the undisturbed run wrote nothing",
        job.name
    );
    let mut rng = 0x5eed ^ job.name.len() as u64;
    let (mut landed, mut leftovers) = (0, 0);
    for k in 0..kills() {
        let _ = std::fs::remove_dir_all(&out);
        // Anywhere in the run, process start included, a little past its end.
        let after = full.mul_f64(1.05 * uniform(&mut rng));
        landed += run_and_kill(&args, after) as usize;
        let mut again = args.clone();
        again.extend(job.rerun.iter().map(|s| s.to_string()));
        run(&again);
        let (got, hidden) = snapshot(&out);
        if job.rerun.contains(&"--resume") {
            assert!(
                hidden.is_empty(),
                "{} resumed, but left {hidden:?}",
                job.name
            );
        }
        leftovers += hidden.len();
        let missing: Vec<_> = want.keys().filter(|f| !got.contains_key(*f)).collect();
        let extra: Vec<_> = got.keys().filter(|f| !want.contains_key(*f)).collect();
        assert!(
            missing.is_empty() && extra.is_empty(),
            "{} killed at {after:?} (kill {k}): missing {missing:?}, extra {extra:?}",
            job.name
        );
        for (f, bytes) in &want {
            assert!(
                &got[f] == bytes,
                "{} killed at {after:?} (kill {k}), re-run: {f} differs from the undisturbed run's",
                job.name
            );
        }
    }
    eprintln!(
        "{}: {} kills ({landed} while running; undisturbed run {full:?}), every re-run the same bytes; \
         {leftovers} temporary files of killed writes left behind",
        job.name,
        kills()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn train_killed_anywhere_resumes_to_the_same_bytes() {
    killed_anywhere(&JOBS[0]);
}

#[test]
fn sweep_killed_anywhere_reruns_to_the_same_bytes() {
    killed_anywhere(&JOBS[1]);
}

#[test]
fn paper_killed_anywhere_reruns_to_the_same_bytes() {
    killed_anywhere(&JOBS[2]);
}
