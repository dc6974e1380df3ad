//! `checkpoint.json`: everything a run of an evolution strategy records
//! besides the strategy's own state file (which it names): progress, the
//! best policy so far, the finalists, the log; and what can be read back
//! from a run folder (its options, whether it finished, its final pick).
use std::path::Path;

use anyhow::Context;
use serde::{Deserialize, Serialize};

use super::finalists::{FinalScore, Finalist};
use super::options::TrainOptions;
use super::run::LogRow;

/// Read a `null` back as −∞ (a best score before any score).
fn null_as_neg_inf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
}

/// What the checkpoint holds besides the optimiser state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct Progress {
    pub(super) iterations_done: usize,
    /// The optimiser state file (in the run folder) matching `iterations_done`
    /// (`checkpoint-K.cma` for CMA-ES, `checkpoint-K.json` for the others).
    pub(super) cma_file: String,
    #[serde(deserialize_with = "null_as_neg_inf")]
    pub(super) best_fitness: f64,
    pub(super) best_params: Vec<f64>,
    pub(super) best_iteration: usize,
    /// (success rate, mean return) of `best_params` on the validation episodes.
    pub(super) best_validation: Option<(f64, f64)>,
    /// Validation episodes behind `best_validation` (pooled under
    /// `TrainOptions::reevaluate`).
    #[serde(default)]
    pub(super) best_episodes: usize,
    /// The best validated policies so far, best first (see `TrainOptions::finalists`).
    #[serde(default)]
    pub(super) finalists: Vec<Finalist>,
    /// The finalist that won the re-validation, once the run has finished.
    #[serde(default)]
    pub(super) final_pick: Option<FinalScore>,
    /// The run finished and its optimiser state files were deleted
    /// (`TrainOptions::keep_checkpoints` off): it can no longer be extended.
    #[serde(default)]
    pub(super) checkpoints_removed: bool,
    /// Restarts made so far (`TrainOptions::restarts`).
    #[serde(default)]
    pub(super) restarts: usize,
    /// The log row the current search began at (0, or the last restart's).
    #[serde(default)]
    pub(super) search_since: usize,
    pub(super) log: Vec<LogRow>,
}

impl Progress {
    /// A run before its first iteration, starting from `params`.
    pub(super) fn fresh(params: Vec<f64>) -> Progress {
        Progress {
            iterations_done: 0,
            cma_file: String::new(),
            best_fitness: f64::NEG_INFINITY,
            best_params: params,
            best_iteration: 0,
            best_validation: None,
            best_episodes: 0,
            finalists: Vec::new(),
            final_pick: None,
            checkpoints_removed: false,
            restarts: 0,
            search_since: 0,
            log: Vec::new(),
        }
    }

    /// Where `best.json` comes from, for the curve: (iteration, label).
    pub(super) fn best_marker(&self) -> Option<(usize, String)> {
        match &self.final_pick {
            Some(f) => Some((
                f.iteration,
                format!("best.json (re-validated {:.0} %)", 100.0 * f.success),
            )),
            None => self.best_validation.map(|(s, _)| {
                (
                    self.best_iteration,
                    format!("best.json (validation {:.0} %)", 100.0 * s),
                )
            }),
        }
    }
}

/// The options a run folder was started with (its `train.json`).
pub fn read_options(out: &Path) -> anyhow::Result<TrainOptions> {
    let path = out.join("train.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read train.json", out.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}", path.display()))
}

/// The progress record of a run folder (its `checkpoint.json`).
pub(super) fn read_progress(out: &Path) -> anyhow::Result<Progress> {
    let path = out.join("checkpoint.json");
    serde_json::from_str(
        &std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?,
    )
    .with_context(|| format!("{}: corrupt checkpoint", path.display()))
}

/// The finalist re-validation result of a finished run folder, if it has one.
pub fn final_pick(out: &Path) -> anyhow::Result<Option<FinalScore>> {
    Ok(read_progress(out)?.final_pick)
}

impl Progress {
    /// Whether the search is over under `opts`: every iteration done, the
    /// step budget spent, or a validation on `target_success`.
    pub(super) fn search_over(&self, opts: &TrainOptions) -> bool {
        let steps: u64 = self.log.iter().map(|r| r.sim_steps).sum();
        let on_target = opts
            .target_success
            .is_some_and(|t| self.best_validation.is_some_and(|(s, _)| s >= t));
        self.iterations_done >= opts.iterations
            || (opts.max_sim_steps > 0 && steps >= opts.max_sim_steps)
            || on_target
    }
}

/// Whether the run in `out`, trained with `opts`, has finished: every
/// iteration done (or the step budget spent) and, if it had finalists to
/// re-validate, their re-validation done. False before its first checkpoint.
pub fn finished(out: &Path, opts: &TrainOptions) -> anyhow::Result<bool> {
    if !out.join("checkpoint.json").exists() {
        return Ok(false);
    }
    let p = read_progress(out)?;
    let done = p.search_over(opts);
    let revalidated = p.final_pick.is_some() || opts.final_episodes == 0 || p.finalists.is_empty();
    Ok(done && revalidated)
}
