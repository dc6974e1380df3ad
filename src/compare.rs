//! CMA-ES against PPO at an equal budget of simulated macro steps (the paper's
//! Figure 4 question), and any other algorithm of the registry
//! (`forage_learn::registry`): for every seed, one run of each algorithm of
//! `--algos` (by default the paper's CMA-ES, `forage train`'s default
//! sep-CMA-ES, λ = 8, tanh output, and PPO, one run per batch size), each
//! into its own run folder under `--out`;
//! then the training curves (mean return and success rate against macro steps,
//! mean over seeds with a min–max band) as one PNG, and a table with the final
//! and the best policy of every run evaluated on the same held-out episodes.
//!
//! Finished runs are not repeated (a killed comparison continues where it
//! stopped; a PPO run resumes from its checkpoint), and `--plot-only` redraws
//! from the run folders.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use serde::Serialize;

use crate::config::Config;
use crate::driver::MlpDriver;
use crate::episode::{eval_seeds, run_many, Summary};
use crate::learn::registry::{Algorithm, Runs};
use crate::progress::{progress, with_threads};
use crate::render::charts::{self, BandKind, LineChart};
use crate::render::io::{PngImage, RgbImage};
use crate::render::training::Charts;
use crate::task::foraging::Foraging;
use crate::train::run::read_log;
use crate::train::{train, LogRow, Observer, TrainMeter, TrainOptions};
use crate::train::{train_ppo, PpoTrainOptions};

/// What to compare, and where (`forage compare`'s flags build it).
#[derive(Debug, Clone)]
pub struct CompareOptions {
    /// The scenario every run trains and is evaluated on.
    pub config: Config,
    /// Folder of the run folders (cmaes-s1, ppo-b24-s1, ...), summary.md and summary.json.
    pub out: PathBuf,
    /// Training budget of every run, in simulated macro steps.
    pub budget: u64,
    /// Run seeds (one run of every algorithm per seed).
    pub seeds: Vec<u64>,
    /// The algorithms compared, from the registry: `cmaes` runs with the
    /// paper's settings, `sepcma` is `forage train`'s default, `ppo` one run
    /// per batch size, any other strategy its own defaults.
    pub algos: Vec<Algorithm>,
    /// PPO batch sizes to compare, in whole episodes per update.
    pub batches: Vec<usize>,
    /// Held-out evaluation episodes for each run's final and best policy.
    pub eval_episodes: usize,
    /// The plot (PNG).
    pub png: PathBuf,
    /// Worker threads (0 = all cores); results do not depend on it.
    pub threads: usize,
    /// Only redraw the plot and the table from the run folders.
    pub plot_only: bool,
}

/// One training run of the comparison: an algorithm of the registry (with
/// its PPO batch size).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Algo {
    /// The registry's entry.
    pub algo: Algorithm,
    /// PPO's episodes per update (`None` for the evolution strategies).
    pub batch: Option<usize>,
}

impl Algo {
    /// The runs of `algos` (PPO once per batch size), in order.
    pub fn all(algos: &[Algorithm], batches: &[usize]) -> Vec<Algo> {
        let mut v = Vec::new();
        for a in algos {
            match a.runs {
                Runs::Ppo => v.extend(batches.iter().map(|&b| Algo {
                    algo: *a,
                    batch: Some(b),
                })),
                Runs::AskTell { .. } => v.push(Algo {
                    algo: *a,
                    batch: None,
                }),
            }
        }
        v
    }

    /// Name in legends and tables.
    pub fn label(&self) -> String {
        match (self.algo.name, self.batch) {
            (_, Some(b)) => format!("PPO, batch {b} episodes"),
            ("cmaes", _) => "CMA-ES (pop 8 x 3 episodes)".into(),
            ("sepcma", _) => "sep-CMA-ES, tanh output (the default)".into(),
            (_, None) => format!("{}, its defaults", self.algo.label),
        }
    }

    fn dir(&self, out: &Path, seed: u64) -> PathBuf {
        match (self.algo.name, self.batch) {
            (_, Some(b)) => out.join(format!("ppo-b{b}-s{seed}")),
            // The folder names of the comparisons made before the registry.
            ("sepcma", _) => out.join(format!("default-s{seed}")),
            (name, None) => out.join(format!("{name}-s{seed}")),
        }
    }
}

/// What one run gave.
#[derive(Clone, Debug, Serialize)]
pub struct RunResult {
    /// Algorithm label.
    pub algo: String,
    /// Run seed.
    pub seed: u64,
    /// Macro steps of training actually simulated.
    pub sim_steps: u64,
    /// Training wall time (s), summed over the log.
    pub wall_seconds: f64,
    /// Mean training return over the last tenth of the budget.
    pub final_train_return: f64,
    /// Training success rate over the last tenth of the budget.
    pub final_train_success: f64,
    /// Best smoothed training return at any point (window = a tenth of the budget).
    pub peak_train_return: f64,
    /// Held-out evaluation of the final policy (CMA-ES mean / PPO mean network).
    pub final_policy: Summary,
    /// Held-out evaluation of `best.json` (chosen by validation during training).
    pub best_policy: Summary,
}

/// Cumulative macro steps and the rows of a run's `log.csv`.
fn curve(dir: &Path) -> anyhow::Result<Vec<(f64, [f64; 5])>> {
    let rows = read_log(&dir.join("log.csv"))?;
    let mut total = 0.0;
    Ok(rows
        .into_iter()
        .map(|r| {
            total += r.sim_steps as f64;
            let row = [
                r.iteration as f64,
                r.mean_reward,
                r.max_reward,
                r.success_rate,
                r.sim_steps as f64,
            ];
            (total, row)
        })
        .collect())
}

/// Mean of column `col` over the rows whose cumulative steps are in (lo, hi].
fn window_mean(c: &[(f64, [f64; 5])], col: usize, lo: f64, hi: f64) -> f64 {
    let v: Vec<f64> = c
        .iter()
        .filter(|(x, r)| *x > lo && *x <= hi && r[col].is_finite())
        .map(|(_, r)| r[col])
        .collect();
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().sum::<f64>() / v.len() as f64
    }
}

/// CMA-ES with the paper's settings for `budget` steps: as many iterations as
/// fit if every episode runs to the time limit (a successful episode ends
/// early, so CMA-ES may use a little less than the budget, never more).
fn cma_options(seed: u64, budget: u64, max_steps: usize) -> TrainOptions {
    let d = TrainOptions::paper();
    let per_iteration = (d.popsize * d.episodes * max_steps).max(1) as u64;
    TrainOptions {
        iterations: (budget / per_iteration).max(1) as usize,
        seed,
        // Equal budgets: no extra model-selection episodes (PPO has none).
        finalists: 0,
        ..d
    }
}

/// A strategy's defaults for `budget` steps, exactly as `forage train --algo
/// NAME --max-sim-steps BUDGET` runs it (finalists included: they are how it
/// picks the policy it ships); for sep-CMA-ES that is `forage train`'s default.
fn default_options(algo: &Algorithm, seed: u64, budget: u64) -> TrainOptions {
    TrainOptions {
        seed,
        max_sim_steps: budget,
        ..TrainOptions::defaults(algo)
    }
}

fn ppo_options(seed: u64, batch: usize, budget: u64) -> PpoTrainOptions {
    let d = PpoTrainOptions::default();
    let cma = TrainOptions::paper();
    PpoTrainOptions {
        iterations: usize::MAX / 2,
        max_sim_steps: budget,
        // Validate after about as many training episodes as CMA-ES does.
        validate_every: (cma.validate_every * cma.popsize * cma.episodes / batch).max(1),
        validate_episodes: cma.validate_episodes,
        ppo: crate::learn::PpoConfig {
            seed,
            episodes_per_update: batch,
            num_envs: batch,
            ..d.ppo
        },
    }
}

/// Rows in a run folder's log (0 if none).
fn logged(dir: &Path) -> usize {
    read_log(&dir.join("log.csv")).map_or(0, |r| r.len())
}

/// Train one run unless its folder already holds it.
fn train_one(
    cfg: &Config,
    algo: &Algo,
    seed: u64,
    a: &CompareOptions,
    what: &str,
) -> anyhow::Result<()> {
    let dir = algo.dir(&a.out, seed);
    // A killed comparison continues each run from its checkpoint.
    let resume = dir.join("checkpoint.json").exists();
    match (algo.algo.name, algo.batch) {
        (_, Some(b)) => {
            let opts = ppo_options(seed, b, a.budget);
            with_step_bar(opts.iterations, opts.max_sim_steps, what, |obs| {
                train_ppo(cfg, &opts, &dir, resume, obs)
            })?;
        }
        ("cmaes", None) => {
            let opts = cma_options(seed, a.budget, cfg.task.max_steps);
            if logged(&dir) >= opts.iterations {
                return Ok(());
            }
            let pb = progress(opts.iterations as u64, what);
            train(
                cfg,
                &opts,
                &dir,
                resume,
                &mut Charts(|_, _: &_, it| pb.set_position(it as u64)),
            )?;
            pb.finish_and_clear();
        }
        (_, None) => {
            let opts = default_options(&algo.algo, seed, a.budget);
            if crate::train::finished(&dir, &opts)? {
                return Ok(());
            }
            with_step_bar(opts.iterations, opts.max_sim_steps, what, |obs| {
                train(cfg, &opts, &dir, resume, obs)
            })?;
        }
    }
    Ok(())
}

/// Run `train_run` with a progress bar that follows its [`TrainMeter`]: the PPO
/// and the registry's strategies report their progress the same way.
fn with_step_bar(
    iterations: usize,
    max_sim_steps: u64,
    what: &str,
    train_run: impl FnOnce(&mut dyn Observer) -> anyhow::Result<Vec<LogRow>>,
) -> anyhow::Result<()> {
    let mut meter = TrainMeter::new(iterations, max_sim_steps);
    let pb = progress(meter.len(1), what);
    train_run(&mut Charts(|_, row: &_, it| {
        pb.set_position(meter.position(1, row, it))
    }))?;
    pb.finish_and_clear();
    Ok(())
}

/// Summarise one finished run: curves from its log, its final and best policy
/// on the evaluation episodes.
fn result_of(
    template: &Foraging,
    algo: &Algo,
    seed: u64,
    a: &CompareOptions,
) -> anyhow::Result<RunResult> {
    let dir = algo.dir(&a.out, seed);
    let c = curve(&dir)?;
    let total = c.last().map_or(0.0, |p| p.0);
    let w = a.budget as f64 / 10.0;
    let mut peak = f64::NEG_INFINITY;
    for (x, _) in &c {
        let m = window_mean(&c, 1, x - w, *x);
        if *x >= w && m > peak {
            peak = m;
        }
    }
    let seeds = eval_seeds(1, a.eval_episodes);
    let eval = |f: &str| -> anyhow::Result<Summary> {
        // Before its first validation an evolution strategy's run has no best.json yet.
        let f = if dir.join(f).exists() { f } else { "mean.json" };
        let path = dir.join(f);
        let d = MlpDriver::load(&path)?; // the error names the file
        let (law, beams) = (template.swarm.law(), template.world.n_beams());
        d.check_layer(law, beams, &path.display().to_string())?;
        Ok(Summary::of(&run_many(template, &d, &seeds)))
    };
    Ok(RunResult {
        algo: algo.label(),
        seed,
        sim_steps: total as u64,
        wall_seconds: wall(&dir),
        final_train_return: window_mean(&c, 1, total - w, total),
        final_train_success: window_mean(&c, 3, total - w, total),
        peak_train_return: peak,
        final_policy: eval("mean.json")?,
        best_policy: eval("best.json")?,
    })
}

/// Training wall seconds of a run (sum of the `wall_seconds` column).
fn wall(dir: &Path) -> f64 {
    read_log(&dir.join("log.csv")).map_or(f64::NAN, |rows| {
        rows.iter()
            .map(|r| r.wall_seconds)
            .filter(|w| w.is_finite())
            .sum()
    })
}

/// Run (or continue) the comparison, then write the plot, `summary.md` and
/// `summary.json`; returns the table (Markdown).
pub fn run_compare(a: &CompareOptions) -> anyhow::Result<String> {
    let cfg = &a.config;
    if a.seeds.is_empty() || a.budget == 0 || a.eval_episodes == 0 {
        anyhow::bail!("--seeds, --budget and --eval-episodes must not be empty or 0");
    }
    if a.batches.contains(&0) {
        anyhow::bail!("--batches: every PPO batch needs at least 1 episode");
    }
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("cannot create `{}`", a.out.display()))?;
    if a.algos.is_empty() {
        anyhow::bail!("--algos: name at least one algorithm");
    }
    let algos = Algo::all(&a.algos, &a.batches);
    let n = algos.len() * a.seeds.len();
    with_threads(a.threads, || -> anyhow::Result<String> {
        if !a.plot_only {
            let mut k = 0;
            for &seed in &a.seeds {
                for algo in &algos {
                    k += 1;
                    let what = format!("[{k}/{n}] {} seed {seed}", algo.label());
                    tracing::info!("{what}: {}", algo.dir(&a.out, seed).display());
                    train_one(cfg, algo, seed, a, &what)?;
                }
            }
        }
        let template = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
        let mut results = Vec::new();
        for algo in &algos {
            for &seed in &a.seeds {
                if logged(&algo.dir(&a.out, seed)) == 0 {
                    // --plot-only over an unfinished comparison.
                    tracing::warn!(
                        "note: no run {}, left out",
                        algo.dir(&a.out, seed).display()
                    );
                    continue;
                }
                results.push(result_of(&template, algo, seed, a)?);
            }
        }
        plot(a, &algos)?;
        let table = table(a, &algos, &results);
        crate::files::write_atomic(&a.out.join("summary.md"), table.as_bytes())?;
        crate::files::write_atomic(
            &a.out.join("summary.json"),
            serde_json::to_string_pretty(&results)?.as_bytes(),
        )?;
        Ok(table)
    })?
}

/// Two stacked panels (return, success rate) against macro steps.
fn plot(a: &CompareOptions, algos: &[Algo]) -> anyhow::Result<()> {
    let points = 40;
    let step = a.budget as f64 / points as f64;
    let w = a.budget as f64 / 10.0;
    let xs: Vec<f64> = (1..=points).map(|i| i as f64 * step).collect();
    let mut panels = Vec::new();
    for (col, y_label, title) in [
        (
            1,
            "mean training return",
            "Return against simulated macro steps",
        ),
        (
            3,
            "training success rate",
            "Success rate against simulated macro steps",
        ),
    ] {
        let mut series = Vec::new();
        for algo in algos {
            let runs: Vec<Vec<f64>> = a
                .seeds
                .iter()
                .map(|&s| {
                    let c = curve(&algo.dir(&a.out, s)).unwrap_or_default();
                    let end = c.last().map_or(0.0, |p| p.0);
                    xs.iter()
                        // Trailing window mean; past the run's end, no value.
                        .map(|&x| {
                            if x > end + step / 2.0 {
                                f64::NAN
                            } else {
                                window_mean(&c, col, x - w, x)
                            }
                        })
                        .collect()
                })
                .collect();
            series.push(charts::mean_with_band(
                format!(
                    "{} ({} seeds)",
                    algo.label(),
                    a.seeds
                        .iter()
                        .filter(|&&s| logged(&algo.dir(&a.out, s)) > 0)
                        .count()
                ),
                &xs,
                &runs,
                BandKind::MinMax,
            ));
        }
        let chart = LineChart {
            title: title.into(),
            x_label: format!(
                "simulated macro steps (curves: trailing mean over {} steps; band: min-max over seeds)",
                if w >= 1000.0 {
                    format!("{:.0}k", w / 1000.0)
                } else {
                    format!("{w:.0}")
                }
            ),
            y_label: y_label.into(),
            series,
            y_range: (col == 3).then_some((0.0, 1.0)),
            width: 1000,
            height: 520,
            ..LineChart::default()
        };
        panels.push(charts::render_line_chart(&chart)?);
    }
    let mut img = RgbImage::new(
        panels[0].width,
        panels.iter().map(|p| p.height).sum(),
        [255, 255, 255],
    );
    let mut off = 0;
    for p in &panels {
        img.data[off..off + p.data.len()].copy_from_slice(&p.data);
        off += p.data.len();
    }
    if let Some(parent) = a.png.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    img.save_png(&a.png)
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (m, sd)
}

/// The Markdown table: one row per algorithm (mean ± sd over seeds), then one per run.
fn table(a: &CompareOptions, algos: &[Algo], results: &[RunResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Budget {} macro steps per run, seeds {:?}; evaluation: {} held-out episodes (forage eval seeds, seed 1).\n",
        a.budget, a.seeds, a.eval_episodes
    );
    let _ = writeln!(
        s,
        "| algorithm | runs | macro steps | train return, last 10 % | peak train return | train success, last 10 % | final policy: success | final policy: return | best.json: success | best.json: return | wall (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
    let pm = |v: &[f64], scale: f64, d: usize| {
        let (m, sd) = mean_sd(v);
        format!("{:.d$} ± {:.d$}", m * scale, sd * scale)
    };
    for algo in algos {
        let r: Vec<&RunResult> = results.iter().filter(|r| r.algo == algo.label()).collect();
        if r.is_empty() {
            continue;
        }
        let col = |f: &dyn Fn(&RunResult) -> f64| r.iter().map(|x| f(x)).collect::<Vec<f64>>();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} % | {} % | {} | {} % | {} | {} |",
            algo.label(),
            r.len(),
            pm(&col(&|x| x.sim_steps as f64), 1.0, 0),
            pm(&col(&|x| x.final_train_return), 1.0, 1),
            pm(&col(&|x| x.peak_train_return), 1.0, 1),
            pm(&col(&|x| x.final_train_success), 100.0, 1),
            pm(&col(&|x| x.final_policy.success_rate), 100.0, 1),
            pm(&col(&|x| x.final_policy.mean_return), 1.0, 1),
            pm(&col(&|x| x.best_policy.success_rate), 100.0, 1),
            pm(&col(&|x| x.best_policy.mean_return), 1.0, 1),
            pm(&col(&|x| x.wall_seconds), 1.0, 0),
        );
    }
    // The paper's claim: PPO loses its policies "after the swarm located the box".
    let _ = writeln!(
        s,
        "\nWhere the final policies fail (held-out episodes; reward cases as shares of all macro steps):\n"
    );
    let _ = writeln!(
        s,
        "| algorithm | reached the box | delivered, of those that reached it | approach (+1) | push (+5) | other (−1) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for algo in algos {
        let r: Vec<&RunResult> = results.iter().filter(|r| r.algo == algo.label()).collect();
        if r.is_empty() {
            continue;
        }
        let col = |f: &dyn Fn(&Summary) -> f64| {
            r.iter().map(|x| f(&x.final_policy)).collect::<Vec<f64>>()
        };
        let given = |x: &Summary| {
            if x.reached_box_rate > 0.0 {
                x.success_rate / x.reached_box_rate
            } else {
                f64::NAN
            }
        };
        let given: Vec<f64> = col(&given).into_iter().filter(|v| v.is_finite()).collect();
        let _ = writeln!(
            s,
            "| {} | {} % | {} % | {} % | {} % | {} % |",
            algo.label(),
            pm(&col(&|x| x.reached_box_rate), 100.0, 1),
            pm(&given, 100.0, 1),
            pm(&col(&|x| x.reward_cases.approach), 100.0, 1),
            pm(&col(&|x| x.reward_cases.push), 100.0, 1),
            pm(&col(&|x| x.reward_cases.other), 100.0, 1),
        );
    }
    let _ = writeln!(s, "\nPer run:\n");
    let _ = writeln!(
        s,
        "| algorithm | seed | macro steps | train return, last 10 % | peak train return | final policy: success (95 % CI) / return | best.json: success (95 % CI) / return |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for r in results {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} | {:.1} | {} / {:.1} | {} / {:.1} |",
            r.algo,
            r.seed,
            r.sim_steps,
            r.final_train_return,
            r.peak_train_return,
            r.final_policy.success_with_ci(1),
            r.final_policy.mean_return,
            r.best_policy.success_with_ci(1),
            r.best_policy.mean_return
        );
    }
    s
}

#[cfg(test)]
mod tests;
