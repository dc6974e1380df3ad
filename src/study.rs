//! A training study (issue #17): several training variants, each run with the
//! same seeds at an equal budget of simulated macro steps; every run's shipped
//! policy (`best.json`) scored on the same held-out episodes; per variant the
//! median, worst and best held-out success, the share of runs at ≥ 80 %, the
//! macro steps and wall time to the first validation at ≥ 80 %; and the
//! validation success against macro steps (median over seeds, min–max band).
//!
//! The runs themselves are `forage train` runs (`forage study` builds their
//! arguments); this module reads their folders, so a killed study continues
//! where it stopped and `--report-only` redraws from what is there.
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::driver::MlpDriver;
use crate::episode::{run_many, Summary};
use crate::render::charts::{self, LineChart};
use crate::task::foraging::Foraging;
use crate::train::run::read_log;

/// Validation success that counts as "reached" (the 80 %).
pub const TARGET: f64 = 0.8;

/// One run of a study: which variant, which seed, where.
#[derive(Clone, Debug)]
pub struct StudyRun {
    /// The variant's name (its folder under the study's `--out`).
    pub variant: String,
    /// Run seed.
    pub seed: u64,
    /// Run folder.
    pub dir: PathBuf,
}

/// What one run gave.
#[derive(Clone, Debug, Serialize)]
pub struct RunOutcome {
    /// The variant's name.
    pub variant: String,
    /// Run seed.
    pub seed: u64,
    /// Iterations logged.
    pub iterations: usize,
    /// Macro steps of training simulated (the log's sum).
    pub sim_steps: u64,
    /// Training wall time (s, the log's sum).
    pub wall_seconds: f64,
    /// The first validation at ≥ 80 %: (iteration, macro steps so far, wall seconds so far).
    pub first_target: Option<(usize, u64, f64)>,
    /// The shipped policy (`best.json`) on the held-out episodes.
    pub held_out: Summary,
    /// Whether its robots followed a U (false under the end-to-end layer: the
    /// table has no U shares for it).
    pub formation: bool,
}

/// Cumulative (macro steps, wall seconds, validation success) after each logged
/// iteration; the success is NaN where no validation ran.
fn validation_curve(dir: &Path) -> anyhow::Result<Vec<(usize, u64, f64, f64)>> {
    let rows = read_log(&dir.join("log.csv"))?;
    let (mut steps, mut wall) = (0u64, 0.0);
    Ok(rows
        .into_iter()
        .map(|r| {
            steps += r.sim_steps;
            if r.wall_seconds.is_finite() {
                wall += r.wall_seconds;
            }
            (r.iteration, steps, wall, r.val_success)
        })
        .collect())
}

/// Read a finished run and score its `best.json` on `seeds` of `template`.
pub fn outcome(template: &Foraging, run: &StudyRun, seeds: &[u64]) -> anyhow::Result<RunOutcome> {
    let c = validation_curve(&run.dir)?;
    let last = c.last().copied().unwrap_or((0, 0, 0.0, f64::NAN));
    let first_target = c
        .iter()
        .find(|r| r.3 >= TARGET)
        .map(|&(it, steps, wall, _)| (it, steps, wall));
    let path = run.dir.join("best.json");
    let d = MlpDriver::load(&path)?; // the error names the file
    let (law, beams) = (template.swarm.law(), template.world.n_beams());
    d.check_layer(law, beams, &path.display().to_string())?;
    Ok(RunOutcome {
        variant: run.variant.clone(),
        seed: run.seed,
        iterations: last.0,
        sim_steps: last.1,
        wall_seconds: last.2,
        first_target,
        held_out: Summary::of(&run_many(template, &d, seeds)),
        formation: template.swarm_cfg.follows_formation(),
    })
}

fn median(v: &mut [f64]) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

/// The study's Markdown report: one row per variant, then one per run.
pub fn table(
    variants: &[(String, String)],
    outcomes: &[RunOutcome],
    budget: u64,
    eval: (u64, usize),
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "Budget {budget} macro steps per run; held-out: {} episodes from eval seed {} (best.json of each run).\n",
        eval.1, eval.0
    );
    let _ = writeln!(
        s,
        "| variant | runs | held-out success: median | worst | best | runs ≥ 80 % | reached 80 % on validation | macro steps to 80 % (median) | wall s to 80 % (median) | wall s per run (median) | steps of a success | outputs clipped | box in the U | first touch | robot–robot contacts / episode | robot–wall contacts / episode |"
    );
    let _ = writeln!(
        s,
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    let pct = |v: Option<f64>| v.map_or("—".into(), |v| format!("{:.1} %", 100.0 * v));
    for (name, _) in variants {
        let r: Vec<&RunOutcome> = outcomes.iter().filter(|o| &o.variant == name).collect();
        if r.is_empty() {
            continue;
        }
        let col = |f: &dyn Fn(&RunOutcome) -> Option<f64>| -> Vec<f64> {
            r.iter().filter_map(|o| f(o)).collect()
        };
        let mut succ = col(&|o| Some(o.held_out.success_rate));
        let worst = succ.iter().copied().fold(f64::INFINITY, f64::min);
        let best = succ.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let at_target = succ.iter().filter(|&&x| x >= TARGET).count();
        let reached = r.iter().filter(|o| o.first_target.is_some()).count();
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {} | {} | {at_target} / {} | {reached} / {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.len(),
            pct(median(&mut succ)),
            pct(Some(worst)),
            pct(Some(best)),
            r.len(),
            r.len(),
            median(&mut col(&|o| o.first_target.map(|t| t.1 as f64)))
                .map_or("—".into(), |v| format!("{:.2} M", v / 1e6)),
            median(&mut col(&|o| o.first_target.map(|t| t.2)))
                .map_or("—".into(), |v| format!("{v:.0}")),
            median(&mut col(&|o| Some(o.wall_seconds))).map_or("—".into(), |v| format!("{v:.0}")),
            median(&mut col(&|o| o.held_out.success_steps()))
                .map_or("—".into(), |v| format!("{v:.0}")),
            pct(median(&mut col(&|o| o.formation.then_some(o.held_out.behaviour.clipped)))),
            pct(median(&mut col(&|o| o.formation.then_some(o.held_out.behaviour.box_in_u)))),
            median(&mut col(&|o| o.held_out.behaviour.first_touch_mean_deg))
                .map_or("—".into(), |v| format!("{v:.0}°")),
            median(&mut col(&|o| Some(o.held_out.safety.robot_contacts)))
                .map_or("—".into(), |v| format!("{v:.1}")),
            median(&mut col(&|o| Some(o.held_out.safety.wall_contacts)))
                .map_or("—".into(), |v| format!("{v:.1}")),
        );
    }
    let _ = writeln!(
        s,
        "\nMedians over the variant's runs; behaviour columns are each run's held-out shares (docs/TRAINING.md says what they measure); contacts are begun per held-out episode (docs/TRACE.md).\n\nPer run:\n"
    );
    let _ = writeln!(
        s,
        "| variant | seed | iterations | macro steps | wall s | first validation ≥ 80 % (iteration, macro steps, wall s) | held-out success (95 % CI) | mean return |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for o in outcomes {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {:.0} | {} | {} | {:.1} |",
            o.variant,
            o.seed,
            o.iterations,
            o.sim_steps,
            o.wall_seconds,
            o.first_target
                .map_or("never".into(), |(i, st, w)| format!("{i}, {st}, {w:.0}")),
            o.held_out.success_with_ci(1),
            o.held_out.mean_return
        );
    }
    let _ = writeln!(s, "\nThe variants' `forage train` arguments:\n");
    for (name, args) in variants {
        let _ = writeln!(s, "- `{name}`: `{args}`");
    }
    s
}

/// Validation success against macro steps: per variant, the median over its
/// runs of the last validation at or before each point, with a min–max band;
/// a run contributes only up to its end.
pub fn plot(path: &Path, budget: u64, variants: &[(String, Vec<PathBuf>)]) -> anyhow::Result<()> {
    let points = 60;
    let xs: Vec<f64> = (1..=points)
        .map(|i| i as f64 * budget as f64 / points as f64)
        .collect();
    let mut series = Vec::new();
    for (name, dirs) in variants {
        let runs: Vec<Vec<f64>> = dirs
            .iter()
            .map(|d| {
                let c = validation_curve(d).unwrap_or_default();
                let end = c.last().map_or(0, |r| r.1) as f64;
                xs.iter()
                    .map(|&x| {
                        if x > end + budget as f64 / points as f64 / 2.0 {
                            return f64::NAN;
                        }
                        c.iter()
                            .take_while(|r| r.1 as f64 <= x)
                            .filter(|r| r.3.is_finite())
                            .last()
                            .map_or(0.0, |r| r.3)
                    })
                    .collect()
            })
            .collect();
        series.push(charts::median_with_band(
            format!("{name} ({} runs)", dirs.len()),
            &xs,
            &runs,
        ));
    }
    let chart = LineChart {
        title: "Validation success against simulated macro steps".into(),
        x_label: "simulated macro steps (line: median over seeds; band: min-max)".into(),
        y_label: "validation success of the kept policy".into(),
        series,
        y_range: Some((0.0, 1.0)),
        width: 1000,
        height: 560,
        ..LineChart::default()
    };
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)?;
    }
    charts::line_chart(path, &chart)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts() {
        assert_eq!(median(&mut []), None);
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
    }
}
