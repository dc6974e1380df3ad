//! Sweeps (Tables 2–4) and the `forage paper` report: counts add up, the paper's
//! columns are the paper's, every figure is a real picture, and `index.md` links
//! only files that exist. Episodes are cut to 40 macro steps to stay fast.
use std::collections::HashSet;
use std::path::{Path, PathBuf};

use forage::config::Config;
use forage::episode::{run_many, Summary};
use forage::paper::{run_paper, PaperOptions, PolicySource};
use forage::policy::{Mlp, PolicyFile};
use forage::sweep::{
    parse_values, row_seeds, run_sweep, AnyDriver, Param, PAPER_TABLE2_BOX_MASS,
    PAPER_TABLE3_BOX_SIZE, PAPER_TABLE4_ROBOTS,
};
use forage::task::Foraging;

fn short_config(steps: usize) -> Config {
    let mut c = Config::default();
    c.task.max_steps = steps;
    c
}

fn tmp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("forage-test-sweep-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

#[test]
fn a_sweep_gives_one_row_per_value_with_counts_that_add_up() {
    let base = short_config(40);
    let values = [0.5, 2.0, 1.25];
    let driver = AnyDriver::baseline();
    let done = std::sync::atomic::AtomicU64::new(0);
    let rows = pool(2)
        .install(|| {
            run_sweep(&base, Param::BoxMass, &values, &driver, 3, 9, &|n| {
                done.fetch_add(n, std::sync::atomic::Ordering::Relaxed);
            })
        })
        .unwrap();
    assert_eq!(rows.len(), values.len());
    assert_eq!(done.into_inner(), 9, "progress counted every episode once");
    let mut all_seeds = HashSet::new();
    for (k, (r, &v)) in rows.iter().zip(&values).enumerate() {
        assert_eq!(r.value, v);
        assert_eq!(r.summary.episodes, 3);
        assert!(r.summary.successes <= r.summary.episodes);
        assert!((r.summary.success_rate - r.summary.successes as f64 / 3.0).abs() < 1e-12);
        assert_eq!(r.seeds, row_seeds(9, k, 3));
        assert_eq!(r.seed_group, k as u64 + 1);
        for s in &r.seeds {
            assert!(all_seeds.insert(*s), "every row has fresh seeds");
        }
        // The row's figures are exactly those of its own episodes in its own setting.
        let cfg = Param::BoxMass.apply(&base, v).unwrap();
        assert_eq!(cfg.world.boxes.mass, v);
        let env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task).unwrap();
        let stats = run_many(&env, &driver, &r.seeds);
        let s = Summary::of(&stats);
        assert_eq!(s.successes, r.summary.successes);
        assert_eq!(s.fail_distance_mean_cm, r.summary.fail_distance_mean_cm);
        assert_eq!(
            stats.iter().filter(|e| !e.success).count(),
            3 - r.summary.successes
        );
        if r.summary.successes < 3 {
            assert!(r.summary.fail_distance_mean_cm > 0.0);
        }
    }
    // 0.5 and 2 kg are in Table 2, 1.25 kg is not.
    assert_eq!(rows[0].paper.unwrap().success_pct, 81.0);
    assert_eq!(rows[1].paper.unwrap().success_pct, 85.0);
    assert!(rows[2].paper.is_none());
    // The same sweep on one thread gives the same rows.
    let again = pool(1)
        .install(|| run_sweep(&base, Param::BoxMass, &values, &driver, 3, 9, &|_| {}))
        .unwrap();
    assert_eq!(again, rows);
}

/// Tables 2–4 as printed in the paper (tab-separated, grams and centimetres).
const PAPER_TEXT: &str = "\
Box Mass (g)	Correct Executions	Fail Distance Mean (cm)	Fail Distance Std (cm)
500	81%	236.92	90.78
1000	80%	182.13	80.15
1500	83%	171.59	90.75
2000	85%	193.76	82.59
Box Size (cm)	Correct Executions	Fail Distance Mean (cm)	Fail Distance Std (cm)
10	70%	264.94	147.51
20	80%	182.13	80.15
30	68%	182.12	85.18
40	29%	167.12	65.69
Num. Robots	Correct Executions	Fail Distance Mean (cm)	Fail Distance Std (cm)	CV
2	65%	173.68	75.54	43.49
3	80%	182.13	80.15	44.00
4	83%	192.22	113.61	59.10
5	67%	221.05	114.64	51.86
6	64%	216.78	125.35	57.82
7	59%	223.71	130.62	58.38
8	40%	236.16	123.38	52.24
9	30%	258.02	137.79	53.40
10	37%	241.39	134.42	55.68
";

#[test]
fn the_paper_columns_are_the_papers_tables() {
    let mut tables: Vec<Vec<Vec<f64>>> = Vec::new();
    for line in PAPER_TEXT.lines() {
        if line.starts_with(|c: char| c.is_alphabetic()) {
            tables.push(Vec::new());
            continue;
        }
        let cells: Vec<f64> = line
            .split('\t')
            .map(|c| c.trim_end_matches('%').parse().unwrap())
            .collect();
        tables.last_mut().unwrap().push(cells);
    }
    // The paper's units → ours: g → kg, cm → m, robots.
    let ours: [(&[forage::sweep::PaperRow], f64); 3] = [
        (&PAPER_TABLE2_BOX_MASS, 1000.0),
        (&PAPER_TABLE3_BOX_SIZE, 100.0),
        (&PAPER_TABLE4_ROBOTS, 1.0),
    ];
    assert_eq!(tables.len(), 3);
    for (t, (rows, unit)) in tables.iter().zip(ours) {
        assert_eq!(t.len(), rows.len());
        for (cells, r) in t.iter().zip(rows) {
            assert!(
                (r.value * unit - cells[0]).abs() < 1e-9,
                "{r:?} vs {cells:?}"
            );
            assert_eq!(r.success_pct, cells[1]);
            assert_eq!(r.fail_mean_cm, cells[2]);
            assert_eq!(r.fail_std_cm, cells[3]);
            assert_eq!(r.cv, cells.get(4).copied());
        }
    }
    assert_eq!(Param::BoxSize.paper_values(), vec![0.1, 0.2, 0.3, 0.4]);
    assert_eq!(Param::Robots.paper_values().len(), 9);
    // The printed table carries the paper's figures beside ours.
    let row = forage::sweep::SweepRow {
        param: Param::Robots,
        value: 9.0,
        summary: Summary {
            episodes: 4,
            successes: 1,
            success_rate: 0.25,
            success_ci95: forage::episode::wilson95(1, 4),
            fail_distance_mean_cm: 100.0,
            fail_distance_std_cm: 10.0,
            cv: 10.0,
            mean_success_steps: 300.0,
            mean_return: 0.0,
            ..Summary::default()
        },
        paper: Param::Robots.paper_row(9.0),
        seed: 1,
        seed_group: 1,
        seeds: vec![1, 2, 3, 4],
    };
    let md = forage::sweep::markdown_table(Param::Robots, &[row]);
    for want in ["| 9 |", "25 % (5–70)", "30 %", "258.02", "137.79", "53.40"] {
        assert!(md.contains(want), "{want} missing in\n{md}");
    }
}

#[test]
fn impossible_values_are_clear_errors() {
    let base = short_config(40);
    for (p, v, needle) in [
        (Param::Robots, 2.5, "whole number"),
        (Param::Robots, 0.0, "whole number"),
        (Param::BoxMass, 500.0, "in kg"),
        (Param::BoxMass, -1.0, "world.boxes.mass"),
        (Param::BoxSize, 0.0, "world.boxes.size"),
        (Param::BoxSize, 3.0, "does not fit"),
        (Param::BoxMass, f64::NAN, "not a number"),
    ] {
        let e = p.apply(&base, v).unwrap_err().to_string();
        assert!(e.contains(p.name()) && e.contains(needle), "{e}");
    }
    assert!(parse_values("0.5, x").is_err());
    assert!(parse_values("").is_err());
    assert_eq!(parse_values("0.5,1, 2").unwrap(), vec![0.5, 1.0, 2.0]);
    // A bad value anywhere in the list fails before any episode runs.
    let n = std::sync::atomic::AtomicU64::new(0);
    let r = run_sweep(
        &base,
        Param::Robots,
        &[3.0, 1e6],
        &AnyDriver::baseline(),
        2,
        1,
        &|k| {
            n.fetch_add(k, std::sync::atomic::Ordering::Relaxed);
        },
    );
    assert!(r.is_err());
    assert_eq!(n.into_inner(), 0);
}

#[test]
fn sweep_command_prints_json_rows_and_writes_csv_and_chart() {
    let out = tmp_dir("cli");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_forage"))
        .args([
            "sweep",
            "--baseline",
            "--param",
            "robots",
            "--values",
            "2,4",
        ])
        .args([
            "--episodes",
            "2",
            "--steps",
            "20",
            "--threads",
            "2",
            "--json",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let i = &v["inputs"];
    assert_eq!(i["command"], "sweep");
    assert!(
        i["policy"].is_null(),
        "the baseline has no policy file: {i}"
    );
    assert_eq!(
        (i["param"].as_str(), i["episodes"].as_u64()),
        (Some("robots"), Some(2))
    );
    assert_eq!(i["values"], serde_json::json!([2.0, 4.0]));
    assert!(i["git_commit"].as_str().is_some_and(|c| !c.is_empty()));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2);
    for (r, want) in rows.iter().zip([2.0, 4.0]) {
        for k in [
            "value",
            "episodes",
            "successes",
            "success_rate",
            "fail_distance_mean_cm",
            "fail_distance_std_cm",
            "cv",
            "seeds",
        ] {
            assert!(r.get(k).is_some(), "missing {k} in {r}");
        }
        assert_eq!(r["value"].as_f64(), Some(want));
        // 20 macro steps deliver nothing: no steps of a win to report (#21).
        assert_eq!(r["successes"], 0);
        assert!(r["mean_success_steps"].is_null(), "{r}");
        assert_eq!(r["success_ci95"][0], 0.0);
        assert_eq!(r["seeds"].as_array().unwrap().len(), 2);
    }
    let csv = std::fs::read_to_string(out.join("robots.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3);
    assert!(csv.lines().nth(2).unwrap().starts_with("robots,4,2,"));
    check_png(&out.join("robots.png"));
    // A bad value is an error naming the parameter, with a non-zero exit.
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_forage"))
        .args([
            "sweep",
            "--baseline",
            "--param",
            "box-mass",
            "--values",
            "1,500",
        ])
        .args(["--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("box-mass"));
    let _ = std::fs::remove_dir_all(&out);
}

/// Decode a PNG; it must be a real, non-blank picture.
fn check_png(path: &Path) {
    let f = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut r = png::Decoder::new(std::io::BufReader::new(f))
        .read_info()
        .unwrap_or_else(|e| panic!("{}: not a PNG: {e}", path.display()));
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    assert!(
        info.width >= 200 && info.height >= 150,
        "{}: {}×{}",
        path.display(),
        info.width,
        info.height
    );
    let ch = info.color_type.samples();
    let colours: HashSet<&[u8]> = buf[..info.buffer_size()].chunks_exact(ch).collect();
    assert!(
        colours.len() > 8,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
}

/// Targets of Markdown links and images, `[..](target)`.
fn md_links(md: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = md;
    while let Some(i) = rest.find("](") {
        rest = &rest[i + 2..];
        let end = rest.find(')').expect("closed link");
        out.push(rest[..end].to_string());
        rest = &rest[end..];
    }
    out
}

#[test]
fn paper_report_draws_every_figure_and_links_only_existing_files() {
    let out = tmp_dir("paper");
    // A tiny random policy with a training log beside it (for Figure 6).
    let pol_dir = out.join("policy");
    std::fs::create_dir_all(&pol_dir).unwrap();
    let mut mlp = Mlp::new(&[6, 8, 3]);
    mlp.init(3);
    let pol = pol_dir.join("tiny.json");
    PolicyFile::new(&mlp, None, serde_json::json!({"iteration": 3}))
        .save(&pol)
        .unwrap();
    std::fs::write(
        pol_dir.join("tiny.log.csv"),
        "iteration,mean_reward,max_reward,success_rate,sim_steps,wall_seconds\n\
         1,-300,-100,0,100,1\n2,-250,-50,0,100,1\n3,-200,20,0.1,100,1\n4,-150,60,0.2,100,1\n",
    )
    .unwrap();
    let report_dir = out.join("report");
    let opts = PaperOptions {
        out: report_dir.clone(),
        policy: PolicySource::File(pol.clone()),
        config: short_config(40),
        config_source: "test".into(),
        episodes: 2,
        seed: 4,
        quiet: true,
        command: "test".into(),
    };
    let rep = pool(2).install(|| run_paper(&opts)).unwrap();
    assert_eq!(rep.sweeps.len(), 3);
    for (p, rows) in &rep.sweeps {
        assert_eq!(rows.len(), p.paper_values().len());
        assert!(rows
            .iter()
            .all(|r| r.summary.episodes == 2 && r.paper.is_some()));
    }
    assert!(rep.notes.is_empty(), "{:?}", rep.notes);
    // Every figure of the paper is there and is a real picture.
    let want = [
        "fig2_formation.png",
        "fig5_potential.png",
        "fig6_training.png",
        "fig7_snapshots/episode.png",
        "fig8_three_boxes/episode.png",
        "sweeps/box-mass.png",
        "sweeps/box-size.png",
        "sweeps/robots.png",
    ];
    for w in want {
        assert!(report_dir.join(w).is_file(), "{w} missing");
    }
    let pngs: Vec<&PathBuf> = rep
        .files
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    assert!(pngs
        .iter()
        .any(|p| p.starts_with(report_dir.join("fig1_membership"))));
    assert!(
        pngs.iter()
            .filter(|p| p.starts_with(report_dir.join("fig7_snapshots")))
            .count()
            >= 4,
        "Figure 7 has several snapshots"
    );
    for p in &pngs {
        check_png(p);
    }
    let gif = std::fs::read(report_dir.join("fig8_three_boxes/episode.gif")).unwrap();
    assert!(gif.starts_with(b"GIF89a") && gif.len() > 1000);
    // index.md: our numbers beside the paper's; links only to files that exist; every picture linked.
    let md = std::fs::read_to_string(&rep.index).unwrap();
    for needle in ["Table 2", "Table 3", "Table 4", "236.92", "29 %", "55.68"] {
        assert!(md.contains(needle), "{needle} missing from index.md");
    }
    let links = md_links(&md);
    assert!(links.len() >= pngs.len());
    for l in &links {
        assert!(!l.starts_with('/'), "links are relative: {l}");
        assert!(
            report_dir.join(l).is_file(),
            "index.md links {l}, which does not exist"
        );
    }
    for p in &pngs {
        let r = p
            .strip_prefix(&report_dir)
            .unwrap()
            .to_string_lossy()
            .to_string();
        assert!(links.contains(&r), "{r} is not linked from index.md");
    }
    // Without a training log, Figure 6 is skipped with a note and not linked.
    std::fs::remove_file(pol_dir.join("tiny.log.csv")).unwrap();
    let report2 = out.join("report2");
    let opts2 = PaperOptions {
        out: report2.clone(),
        episodes: 1,
        ..opts
    };
    let rep2 = pool(2).install(|| run_paper(&opts2)).unwrap();
    assert!(rep2.notes.iter().any(|n| n.contains("Figure 6")));
    assert!(!report2.join("fig6_training.png").exists());
    let md2 = std::fs::read_to_string(&rep2.index).unwrap();
    for l in md_links(&md2) {
        assert!(report2.join(&l).is_file(), "{l}");
    }
    let _ = std::fs::remove_dir_all(&out);
}
