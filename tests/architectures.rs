//! The three lower layers of issue #35 from the command line: a policy trained
//! end to end records its controller, runs where it belongs, and is refused by
//! name where it does not; the formation's drivers are refused under it;
//! PPO trains its robots as agents; occlusion-rule robots (issue #33) take
//! no formation policy.
#[path = "common/cli.rs"]
mod cli;

use cli::{fails, ok, tmp};
use std::path::{Path, PathBuf};

/// A two-iteration end-to-end run on short episodes: its best.json.
fn train_end_to_end(dir: &Path) -> PathBuf {
    let d = dir.to_str().unwrap();
    ok(&[
        "train",
        "--controller",
        "end-to-end",
        "--engine",
        "fast",
        "--steps",
        "20",
        "--iterations",
        "2",
        "--episodes",
        "2",
        "--hidden",
        "8",
        "--validate-every",
        "2",
        "--validate-episodes",
        "2",
        "--finalists",
        "1",
        "--final-episodes",
        "2",
        "--out",
        d,
    ]);
    dir.join("best.json")
}

#[test]
fn an_end_to_end_policy_runs_end_to_end_and_nowhere_else() {
    let dir = tmp("e2e");
    let best = train_end_to_end(&dir);
    let p = best.to_str().unwrap();
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&best).unwrap()).unwrap();
    assert_eq!(v["metadata"]["controller"], "end-to-end");
    // A robot's network: 13 beams + box, nest and wheels in, two wheels out.
    assert_eq!(v["arch"]["sizes"], serde_json::json!([19, 8, 2]));
    let names = v["metadata"]["observation"].as_array().unwrap();
    assert_eq!(names.len(), 19);
    assert_eq!(names[0], "lidar0");
    assert_eq!(names[18], "wheel_right");

    let eval = [
        "eval",
        "--policy",
        p,
        "--controller",
        "end-to-end",
        "--episodes",
        "3",
        "--steps",
        "30",
    ];
    let out = ok(&eval);
    assert!(out.contains("end-to-end robots"), "{out}");
    assert!(out.contains("contacts "), "{out}");
    assert!(!out.contains("box in the U"), "no U to report: {out}");
    // The JSON names the layer and carries the safety figures of its episodes.
    let json = ok(&[&eval[..], &["--json"]].concat());
    let j: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(j["inputs"]["controller"], "end-to-end", "{json}");
    assert!(j["safety"]["min_wall_gap_m"].is_number(), "{json}");

    // Its replay page draws no U: the robots follow none.
    let page = dir.join("e2e.html");
    ok(&[
        "render",
        "--policy",
        p,
        "--controller",
        "end-to-end",
        "--steps",
        "5",
        "--html",
        page.to_str().unwrap(),
    ]);
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(
        html.contains("\"formation\":false"),
        "the page should leave out the U"
    );

    // Over the formation's layers it is refused, naming the file and the fix.
    for layer in [None, Some("fuzzy"), Some("go-to-point")] {
        let mut args = vec!["eval", "--policy", p, "--episodes", "1"];
        if let Some(l) = layer {
            args.extend(["--controller", l]);
        }
        let e = fails(&args);
        assert!(
            e.contains(p) && e.contains("--controller end-to-end"),
            "{e}"
        );
    }
    let e = fails(&[
        "render",
        "--policy",
        p,
        "--out",
        dir.join("x.png").to_str().unwrap(),
    ]);
    assert!(e.contains(p), "{e}");
    let e = fails(&[
        "sweep",
        "--param",
        "robots",
        "--values",
        "3",
        "--policy",
        p,
        "--episodes",
        "1",
    ]);
    assert!(e.contains(p), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_formation_drivers_are_refused_end_to_end() {
    let e = fails(&["eval", "--controller", "end-to-end", "--episodes", "1"]);
    assert!(
        e.contains("policies/paper.json") && e.contains("hybrid"),
        "{e}"
    );
    let e = fails(&["baseline", "--controller", "end-to-end", "--episodes", "1"]);
    assert!(e.contains("scripted baseline"), "{e}");
}

#[test]
fn occlusion_slots_run_the_baseline_and_refuse_formation_policies_and_training() {
    let out = ok(&[
        "baseline",
        "--slots",
        "occlusion",
        "--engine",
        "fast",
        "--episodes",
        "2",
    ]);
    assert!(
        out.contains("occlusion rule") && out.contains("occlusion-rule slots"),
        "{out}"
    );
    let e = fails(&["eval", "--slots", "occlusion", "--episodes", "1"]);
    assert!(
        e.contains("policies/paper.json") && e.contains("swarm.slots"),
        "{e}"
    );
    let dir = tmp("occlusion-train");
    let e = fails(&[
        "train",
        "--slots",
        "occlusion",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(e.contains("no policy to train"), "{e}");
    let e = fails(&[
        "baseline",
        "--slots",
        "occlusion",
        "--controller",
        "end-to-end",
    ]);
    assert!(e.contains("swarm.slots") && e.contains("end-to-end"), "{e}");
}

/// PPO over end-to-end robots (IPPO, every robot an agent) for `iterations`
/// updates of 2 short episodes, resuming what `dir` holds.
fn train_ippo(dir: &Path, iterations: &str) {
    ok(&[
        "train",
        "--algo",
        "ppo",
        "--controller",
        "end-to-end",
        "--engine",
        "fast",
        "--steps",
        "20",
        "--iterations",
        iterations,
        "--batch",
        "2",
        "--minibatches",
        "4",
        "--epochs",
        "2",
        "--hidden",
        "8",
        "--validate-every",
        "1",
        "--validate-episodes",
        "2",
        "--resume",
        "--out",
        dir.to_str().unwrap(),
    ]);
}

#[test]
fn ppo_trains_end_to_end_robots_as_agents_and_resumes_exactly() {
    let (a, b) = (tmp("ippo-a"), tmp("ippo-b"));
    train_ippo(&a, "2");
    let best = a.join("best.json");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&best).unwrap()).unwrap();
    assert_eq!(v["metadata"]["controller"], "end-to-end");
    assert_eq!(v["metadata"]["algorithm"], "ppo");
    assert_eq!(v["arch"]["sizes"], serde_json::json!([19, 8, 2]));
    assert_eq!(v["obs_norm"]["mean"].as_array().unwrap().len(), 19);
    // The log counts macro steps (2 episodes of 20), not control periods or robots.
    let log = std::fs::read_to_string(a.join("log.csv")).unwrap();
    let steps: Vec<&str> = log
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(4).unwrap())
        .collect();
    assert_eq!(steps, ["40", "40"], "{log}");
    let out = ok(&[
        "eval",
        "--policy",
        best.to_str().unwrap(),
        "--controller",
        "end-to-end",
        "--episodes",
        "2",
        "--steps",
        "20",
    ]);
    assert!(out.contains("end-to-end robots"), "{out}");
    // Stopped after one update and resumed: the same learner as never stopping.
    train_ippo(&b, "1");
    train_ippo(&b, "2");
    let read = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert!(
        read(&a, "mean.json") == read(&b, "mean.json"),
        "mean.json differs"
    );
    // best.json's metadata records the --iterations of the session that saved it.
    let params = |d: &Path| {
        serde_json::from_str::<serde_json::Value>(&read(d, "best.json")).unwrap()["params"].clone()
    };
    assert_eq!(params(&a), params(&b));
    for d in [a, b] {
        let _ = std::fs::remove_dir_all(d);
    }
}
