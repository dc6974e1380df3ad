//! `forage paper`: the paper's experiments in one run — the three sweeps (Tables 2–4)
//! and every figure (1, 2, 5, 6, 7, 8) — into one folder with an `index.md` that
//! puts our numbers beside the paper's and links every picture it made.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{anyhow, bail, Context};

use crate::config::Config;
use crate::episode::{episode_seed, run_episode, run_many, SeedDomain, Trace};
use crate::fuzzy::Engine;
use crate::render::charts::{training_curve, Marker, TrainingFigure};
use crate::render::episode::save_episode;
use crate::render::formation::{save_formation_png, u_slots, FormationDiagram};
use crate::render::potential::{save_potential_png, PotentialFigure};
use crate::sweep::{markdown_table, run_sweep, save_sweep, AnyDriver, Param, SweepRow};
use crate::task::foraging::Foraging;
use crate::train::run::{find_training_log, read_log, GIT_COMMIT};
use crate::train::{train_sessions, TrainMeter, TrainOptions};

/// Where the policy comes from.
#[derive(Clone, Debug)]
pub enum PolicySource {
    /// A policy file (JSON).
    File(PathBuf),
    /// Train first into `<out>/train/` with these options, this many
    /// sessions and on this engine, then use its `best.json`.
    Train(Box<TrainOptions>, usize, forage_sim::PhysicsEngine),
    /// No policy: the scripted baseline drives (a reference, and fast tests).
    Baseline,
}

/// Everything `forage paper` needs.
#[derive(Clone, Debug)]
pub struct PaperOptions {
    /// Output folder (`report/`).
    pub out: PathBuf,
    /// The driver.
    pub policy: PolicySource,
    /// The base scenario (the paper's setting by default); each sweep changes one field.
    pub config: Config,
    /// Where `config` came from, for the report ("defaults (= configs/paper.toml)" or a path).
    pub config_source: String,
    /// Episodes per sweep row (the paper: 100).
    pub episodes: usize,
    /// Evaluation seed.
    pub seed: u64,
    /// Hide the progress bars.
    pub quiet: bool,
    /// The command line, written into the report.
    pub command: String,
}

/// What a run produced.
#[derive(Clone, Debug)]
pub struct PaperReport {
    /// `index.md`.
    pub index: PathBuf,
    /// Every file written (pictures, CSVs, JSON, index).
    pub files: Vec<PathBuf>,
    /// The sweeps, in table order.
    pub sweeps: Vec<(Param, Vec<SweepRow>)>,
    /// Things left out, with the reason (e.g. no training log for Figure 6).
    pub notes: Vec<String>,
    /// Wall seconds per stage.
    pub stages: Vec<(String, f64)>,
    /// Total wall seconds.
    pub wall_seconds: f64,
}

fn bar(len: u64, what: &str, quiet: bool) -> indicatif::ProgressBar {
    let pb = crate::progress::progress(len, what);
    if quiet {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    pb
}

/// Report the stage just finished on stderr (the bars vanish when done, and are
/// hidden altogether when stderr is not a terminal, e.g. in a log file).
fn say(o: &PaperOptions, stages: &[(String, f64)]) {
    if let (false, Some((name, t))) = (o.quiet, stages.last()) {
        tracing::info!("{name}: done in {t:.1} s");
    }
}

/// The rule base the config's controllers use, as an engine (for Figure 1).
fn rule_engine(cfg: &Config) -> anyhow::Result<(Engine, String)> {
    let (text, name) = if cfg.swarm.rules.is_empty() {
        (
            crate::swarm::controller::PAPER_RULES.to_string(),
            "rules/paper.fll".to_string(),
        )
    } else {
        (
            std::fs::read_to_string(&cfg.swarm.rules)
                .with_context(|| format!("swarm.rules: cannot read `{}`", cfg.swarm.rules))?,
            cfg.swarm.rules.clone(),
        )
    };
    let e = Engine::from_fll(&text).map_err(|e| anyhow!("{name}: {e}"))?;
    Ok((e, name))
}

/// Record one episode of `cfg` for a figure: among `tries` candidate seeds of
/// figure group `group`, the first that delivers every box, else the one that
/// delivered most (ties: the first). Returns the trace and a one-line summary.
fn figure_episode(
    cfg: &Config,
    driver: &AnyDriver,
    seed: u64,
    group: u64,
    tries: usize,
) -> anyhow::Result<(Trace, String)> {
    let env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
    let seeds: Vec<u64> = (0..tries as u64)
        .map(|i| episode_seed(SeedDomain::Eval, seed, group, i))
        .collect();
    let stats = run_many(&env, driver, &seeds);
    let pick = stats.iter().position(|s| s.success).unwrap_or_else(|| {
        // Most boxes delivered, then the box closest to the nest.
        (0..stats.len())
            .min_by(|&a, &b| {
                stats[b]
                    .delivered
                    .cmp(&stats[a].delivered)
                    .then(stats[a].final_distance.total_cmp(&stats[b].final_distance))
            })
            .unwrap_or(0)
    });
    let mut env = env;
    let mut d = driver.clone();
    let mut trace = Trace::default();
    let s = run_episode(&mut env, &mut d, seeds[pick], Some(&mut trace));
    let what = format!(
        "episode seed {} (candidate {} of {tries}): {}, {} of {} box(es) delivered in {} steps, final box–goal distance {:.2} m",
        seeds[pick],
        pick + 1,
        if s.success { "success" } else { "failed" },
        s.delivered,
        cfg.task.boxes,
        s.steps,
        s.final_distance
    );
    Ok((trace, what))
}

fn rel(out: &Path, p: &Path) -> String {
    p.strip_prefix(out)
        .unwrap_or(p)
        .to_string_lossy()
        .replace('\\', "/")
}

/// Run everything into `o.out` on the current rayon pool; returns what was written.
pub fn run_paper(o: &PaperOptions) -> anyhow::Result<PaperReport> {
    let t_all = Instant::now();
    let out = o.out.clone();
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    if o.episodes == 0 {
        bail!("--episodes 0: need at least one episode per sweep row");
    }
    let cfg = &o.config;
    let mut files: Vec<PathBuf> = Vec::new();
    let mut notes: Vec<String> = Vec::new();
    let mut stages: Vec<(String, f64)> = Vec::new();

    // Stage 0: the policy.
    let t = Instant::now();
    let (driver, who, policy_path) = match &o.policy {
        PolicySource::File(p) => (
            AnyDriver::policy(p)?,
            p.display().to_string(),
            Some(p.clone()),
        ),
        PolicySource::Baseline => (AnyDriver::baseline(), "scripted baseline".to_string(), None),
        PolicySource::Train(opts, sessions, engine) => {
            let dir = out.join("train");
            let mut meter = TrainMeter::new(opts.iterations, opts.max_sim_steps);
            let pb = bar(meter.len(*sessions), "train", o.quiet);
            // Trained on the engine `forage train` would pick, evaluated on `cfg`'s.
            let mut train_cfg = cfg.clone();
            train_cfg.world.physics.engine = *engine;
            // resume = true: a killed `forage paper --train` continues its training.
            train_sessions(
                &train_cfg,
                opts,
                *sessions,
                &dir,
                true,
                &mut crate::render::training::Charts(|k, row: &crate::train::LogRow, it| {
                    pb.set_position(meter.position(k, row, it));
                    pb.set_message(format!("success {:.0} %", 100.0 * row.success_rate));
                }),
            )?;
            pb.finish_and_clear();
            let p = dir.join("best.json");
            stages.push(("train".into(), t.elapsed().as_secs_f64()));
            say(o, &stages);
            (AnyDriver::policy(&p)?, p.display().to_string(), Some(p))
        }
    };
    driver.check_layer(cfg, &who)?;
    // Pictures name the policy by its file name only: a long path would not fit.
    let short = policy_path
        .as_deref()
        .and_then(|p| p.file_name())
        .map_or(who.clone(), |n| n.to_string_lossy().to_string());
    // Validate every sweep value before the long part starts.
    for p in Param::ALL {
        for v in p.paper_values() {
            p.apply(cfg, v)?;
        }
    }

    // Stages 1–3: the sweeps.
    let sweep_dir = out.join("sweeps");
    let mut sweeps = Vec::new();
    for p in Param::ALL {
        let t = Instant::now();
        let values = p.paper_values();
        let pb = bar(
            (values.len() * o.episodes) as u64,
            &format!("sweep {}", p.name()),
            o.quiet,
        );
        let rows = run_sweep(cfg, p, &values, &driver, o.episodes, o.seed, &|n| pb.inc(n))?;
        pb.finish_and_clear();
        let (csv, png) = save_sweep(&sweep_dir, p, &rows, &short)?;
        files.push(csv);
        files.push(png);
        stages.push((format!("sweep {}", p.name()), t.elapsed().as_secs_f64()));
        say(o, &stages);
        sweeps.push((p, rows));
    }
    let json_path = sweep_dir.join("sweeps.json");
    let all: Vec<&SweepRow> = sweeps.iter().flat_map(|(_, r)| r).collect();
    crate::files::write_atomic(&json_path, serde_json::to_string_pretty(&all)?.as_bytes())?;
    files.push(json_path);

    // Stage 4: the figures.
    let t = Instant::now();
    let pb = bar(6, "figures", o.quiet);
    let mut figs: Vec<(String, Vec<PathBuf>, String)> = Vec::new();

    // Figure 1: membership functions of the rule base the controllers use.
    pb.set_message("Fig. 1 membership functions");
    let (engine, rules_name) = rule_engine(cfg)?;
    let f1 =
        crate::render::membership::plot_engine(&engine, &out.join("fig1_membership"), 640, 360)?;
    figs.push((
        "Figure 1 — membership functions".into(),
        f1.clone(),
        format!("Every input and output variable of `{rules_name}`."),
    ));
    files.extend(f1);
    pb.inc(1);

    // Figure 2: the U formation of the configured swarm.
    pb.set_message("Fig. 2 formation");
    let f = &cfg.swarm.formation;
    let n = cfg.swarm.robots;
    let p2 = out.join("fig2_formation.png");
    save_formation_png(
        &p2,
        &FormationDiagram {
            slots: u_slots(0.0, 0.0, 0.0, f.radius, f.alpha, n),
            x: 0.0,
            y: 0.0,
            theta: 0.0,
            radius: f.radius,
            alpha: f.alpha,
            robot_radius: cfg.world.robot.radius,
            size_px: 600,
        },
    )?;
    figs.push((
        "Figure 2 — the U formation".into(),
        vec![p2.clone()],
        format!(
            "{n} robots on a circle of radius C = {} m, opening α = {:.0}°, β = (2π − α)/n = {:.0}°.",
            f.radius,
            f.alpha.to_degrees(),
            ((std::f64::consts::TAU - f.alpha) / n as f64).to_degrees()
        ),
    ));
    files.push(p2);
    pb.inc(1);

    // Figure 5: the reward potential around a box for the configured nest.
    pb.set_message("Fig. 5 potential");
    let p5 = out.join("fig5_potential.png");
    let fig5 = PotentialFigure {
        box_size: cfg.world.boxes.size,
        goal: cfg.task.nest.centre(),
        robot_radius: cfg.world.robot.radius,
        beta: cfg.task.beta,
        epsilon: cfg.task.epsilon,
        attractor: cfg.task.attractor,
        ..PotentialFigure::default()
    };
    save_potential_png(&p5, &fig5, 360)?;
    figs.push((
        "Figure 5 — reward potential U".into(),
        vec![p5.clone()],
        format!(
            "Box at ({}, {}) m, goal (nest centre) at ({}, {}) m, β = {}, ε = {}.",
            fig5.box_xy.0, fig5.box_xy.1, fig5.goal.0, fig5.goal.1, fig5.beta, fig5.epsilon
        ),
    ));
    files.push(p5);
    pb.inc(1);

    // Figure 6: the training curve, if the policy's run log is at hand.
    pb.set_message("Fig. 6 training curve");
    match policy_path.as_deref().map(|p| (p, find_training_log(p))) {
        Some((pp, Some(log))) => {
            let logged = read_log(&log)?;
            let rows: Vec<(f64, f64, f64)> = logged
                .iter()
                .map(|r| (r.iteration as f64, r.mean_reward, r.max_reward))
                .collect();
            if rows.is_empty() {
                bail!("{}: no iterations logged yet", log.display());
            }
            let file = crate::policy::PolicyFile::load(pp).ok();
            let marker = file
                .as_ref()
                .and_then(|f| f.metadata.get("iteration").and_then(|v| v.as_f64()))
                .map(|x| Marker {
                    x,
                    label: "this policy".into(),
                });
            // The trainer's name as the policy file records it, written as the
            // registry writes it (sep-CMA-ES, not SEP-CMA-ES).
            let label = file
                .as_ref()
                .and_then(|f| f.metadata.get("algorithm").and_then(|v| v.as_str()))
                .unwrap_or("cma-es");
            let algo = crate::learn::registry::ALGORITHMS
                .iter()
                .find(|a| a.label == label)
                .map_or_else(|| label.to_uppercase(), |a| a.title.to_string());
            let p6 = out.join("fig6_training.png");
            let title = format!("Training ({algo}): reward per iteration");
            training_curve(
                &p6,
                &TrainingFigure {
                    title,
                    points: rows.clone(),
                    validation: crate::train::run::validation_points(&logged),
                    marker,
                    ..TrainingFigure::default()
                },
            )?;
            figs.push((
                "Figure 6 — training curve".into(),
                vec![p6.clone()],
                format!(
                    "Mean and best candidate return per iteration (faint; solid: their rolling mean), validation success on the right axis where the run validated, from `{}` ({} iterations).",
                    log.display(),
                    rows.len()
                ),
            ));
            files.push(p6);
        }
        Some((pp, None)) => notes.push(format!(
            "Figure 6 skipped: no training log beside `{}` (looked for `{}.log.csv` and `log.csv`).",
            pp.display(),
            pp.file_stem().unwrap_or_default().to_string_lossy()
        )),
        None => notes.push("Figure 6 skipped: the scripted baseline has no training curve.".into()),
    }
    pb.inc(1);

    // Figure 7: snapshots of one episode in the base setting.
    pb.set_message("Fig. 7 snapshots");
    let (trace, what7) = figure_episode(cfg, &driver, o.seed, 1000, 8)?;
    let f7 = save_episode(&trace, &out.join("fig7_snapshots"), &short, 6, false)?;
    figs.push((
        "Figure 7 — snapshots of one episode".into(),
        f7.clone(),
        format!("Robots red, box green, nest blue; {what7}. The last picture is the final state with every robot's path."),
    ));
    files.extend(f7);
    pb.inc(1);

    // Figure 8: three robots, three boxes delivered one after another.
    pb.set_message("Fig. 8 three boxes");
    let mut c8 = cfg.clone();
    c8.swarm.robots = 3;
    c8.task.boxes = 3;
    // Each box gets the single-box step budget (the paper does not give Figure 8's).
    c8.task.max_steps = cfg.task.max_steps * 3;
    c8.validate()
        .map_err(|e| anyhow!("Figure 8 setting (3 robots, 3 boxes): {e}"))?;
    let (trace, what8) = figure_episode(&c8, &driver, o.seed, 1001, 4)?;
    let f8 = save_episode(&trace, &out.join("fig8_three_boxes"), &short, 0, true)?;
    figs.push((
        "Figure 8 — three robots, three boxes".into(),
        f8.clone(),
        format!("Each robot's path in its own colour, its start marked; {what8} (budget {} steps). Also as an animation.", c8.task.max_steps),
    ));
    files.extend(f8);
    pb.inc(1);
    pb.finish_and_clear();
    stages.push(("figures".into(), t.elapsed().as_secs_f64()));
    say(o, &stages);

    let wall = t_all.elapsed().as_secs_f64();
    let index = out.join("index.md");
    let md = index_markdown(o, &who, &sweeps, &figs, &notes, &stages, wall, &out);
    crate::files::write_atomic(&index, md.as_bytes())?;
    files.push(index.clone());
    Ok(PaperReport {
        index,
        files,
        sweeps,
        notes,
        stages,
        wall_seconds: wall,
    })
}

#[allow(clippy::too_many_arguments)]
fn index_markdown(
    o: &PaperOptions,
    who: &str,
    sweeps: &[(Param, Vec<SweepRow>)],
    figs: &[(String, Vec<PathBuf>, String)],
    notes: &[String],
    stages: &[(String, f64)],
    wall: f64,
    out: &Path,
) -> String {
    let c = &o.config;
    let mut s = String::new();
    let _ = writeln!(s, "# forage: the paper's experiments\n");
    let _ = writeln!(s, "Made by `{}`.\n", o.command);
    let _ = writeln!(s, "| | |\n|---|---|");
    let _ = writeln!(s, "| driver | {who} |");
    let _ = writeln!(s, "| config | {} |", o.config_source);
    let _ = writeln!(
        s,
        "| base setting (each table varies one field) | {} robots, box {} m / {} kg, {} macro steps per episode |",
        c.swarm.robots, c.world.boxes.size, c.world.boxes.mass, c.task.max_steps
    );
    let _ = writeln!(s, "| episodes per row | {} (the paper: 100) |", o.episodes);
    let _ = writeln!(
        s,
        "| seeds | evaluation seed {}; row k of every table uses `episode_seed(Eval, {}, k + 1, i)` (listed in the CSVs), so the base setting's row is the same episodes in all three tables, as in the paper |",
        o.seed, o.seed
    );
    let _ = writeln!(s, "| git commit | {} |", GIT_COMMIT);
    let _ = writeln!(s, "| wall time | {wall:.1} s |\n");
    let _ = writeln!(
        s,
        "Success = the box reached the nest within the episode's steps. The failure distance is the final box–goal (nest centre) distance of the failed episodes; CV = std/mean × 100. The paper gives CV only in Table 4.\n"
    );
    for (p, rows) in sweeps {
        let _ = writeln!(s, "## {}\n", p.table());
        s.push_str(&markdown_table(*p, rows));
        let png = out.join("sweeps").join(format!("{}.png", p.name()));
        let csv = out.join("sweeps").join(format!("{}.csv", p.name()));
        let _ = writeln!(
            s,
            "\n![{} success, ours vs the paper]({})\n\nData: [{}]({})\n",
            p.name(),
            rel(out, &png),
            rel(out, &csv),
            rel(out, &csv)
        );
    }
    let _ = writeln!(
        s,
        "All rows as JSON: [sweeps/sweeps.json](sweeps/sweeps.json)\n"
    );
    let _ = writeln!(s, "## Figures\n");
    for (title, paths, caption) in figs {
        let _ = writeln!(s, "### {title}\n\n{caption}\n");
        for p in paths.iter().filter(|p| p.is_file()) {
            let r = rel(out, p);
            let name = p.file_name().unwrap_or_default().to_string_lossy();
            let _ = writeln!(s, "![{name}]({r})");
        }
        s.push('\n');
    }
    if !notes.is_empty() {
        let _ = writeln!(s, "## Notes\n");
        for n in notes {
            let _ = writeln!(s, "- {n}");
        }
        s.push('\n');
    }
    let _ = writeln!(s, "## Wall time per stage\n\n| stage | s |\n|---|---:|");
    for (name, t) in stages {
        let _ = writeln!(s, "| {name} | {t:.1} |");
    }
    let _ = writeln!(s, "| **total** | **{wall:.1}** |");
    s
}
