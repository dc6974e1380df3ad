//! The archive of finalists: the best few validated policies of a run, kept
//! sorted, and their re-validation at the end on episodes none of them was
//! selected on (picking the best of ~100 noisy validations flatters the winner).
use serde::{Deserialize, Serialize};

use super::options::{policy_file, TrainOptions};
use super::randomize::EnvSource;
use super::run::{write_csv, RunDir};
use super::score::{better_validation, score_on, success_and_return};
use super::team::Team;
use crate::config::Config;
use crate::episode::{episode_seed, SeedDomain};
use crate::policy::Mlp;

/// A validated policy kept for the final re-validation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Finalist {
    /// Iteration it was validated at.
    pub iteration: usize,
    /// Its parameters.
    pub params: Vec<f64>,
    /// (success rate, mean return) on the regular validation episodes.
    pub validation: (f64, f64),
}

/// One finalist's re-validation result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinalScore {
    /// Iteration the finalist was validated at.
    pub iteration: usize,
    /// Its success rate on the regular validation episodes.
    pub validation_success: f64,
    /// Its success rate on the re-validation episodes.
    pub success: f64,
    /// Its mean return on the re-validation episodes.
    pub mean_return: f64,
}

/// Replace the finalist holding `params` (if any) by its new validation.
pub fn rescore(list: &mut Vec<Finalist>, k: usize, params: &[f64], v: (f64, f64)) {
    if let Some(i) = list.iter().position(|f| f.params == params) {
        let f = list.remove(i);
        offer(list, k, f.iteration, params, v);
    }
}

/// Offer a validated policy to the finalists (kept sorted, at most `k`).
pub fn offer(list: &mut Vec<Finalist>, k: usize, iteration: usize, params: &[f64], v: (f64, f64)) {
    if k == 0 {
        return;
    }
    let pos = list
        .iter()
        .position(|f| better_validation(v, f.validation))
        .unwrap_or(list.len());
    if pos < k {
        list.insert(
            pos,
            Finalist {
                iteration,
                params: params.to_vec(),
                validation: v,
            },
        );
        list.truncate(k);
    }
}

/// One row of `finalists.csv`.
#[derive(Serialize)]
struct FinalistRow {
    rank: usize,
    iteration: usize,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    validation_success: f64,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    final_success: f64,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    final_mean_return: f64,
    chosen: bool,
}

/// Re-score the finalists on `final_episodes` validation episodes they were
/// never selected on, write the winner to `best.json` and every score to
/// `finalists.csv`.
/// Returns the winner's index in `finalists` and its score.
pub fn revalidate(
    team: &dyn Team,
    run: &RunDir,
    envs: &EnvSource,
    net: &Mlp,
    cfg: &Config,
    opts: &TrainOptions,
    finalists: &[Finalist],
) -> anyhow::Result<(usize, FinalScore)> {
    // Index 1 of the validation domain: disjoint from the regular validation
    // episodes (index 0), from training and from `forage eval`.
    let seeds: Vec<u64> = (0..opts.final_episodes as u64)
        .map(|e| episode_seed(SeedDomain::Validation, opts.seed, 1, e))
        .collect();
    let params: Vec<Vec<f64>> = finalists.iter().map(|f| f.params.clone()).collect();
    let stats = score_on(team, envs, net, &params, &seeds)?;
    let scores: Vec<FinalScore> = finalists
        .iter()
        .zip(&stats)
        .map(|(f, st)| {
            let (success, mean_return) = success_and_return(st);
            FinalScore {
                iteration: f.iteration,
                validation_success: f.validation.0,
                success,
                mean_return,
            }
        })
        .collect();
    let mut win = 0;
    for (i, s) in scores.iter().enumerate() {
        let w = &scores[win];
        if better_validation((s.success, s.mean_return), (w.success, w.mean_return)) {
            win = i;
        }
    }
    let rows: Vec<FinalistRow> = scores
        .iter()
        .enumerate()
        .map(|(i, s)| FinalistRow {
            rank: i + 1,
            iteration: s.iteration,
            validation_success: s.validation_success,
            final_success: s.success,
            final_mean_return: s.mean_return,
            chosen: i == win,
        })
        .collect();
    if team.is_root() {
        write_csv(&run.path("finalists.csv"), &rows)?;
    }
    let w = scores[win].clone();
    let mut file = policy_file(
        net,
        &finalists[win].params,
        cfg,
        opts,
        w.iteration,
        w.mean_return,
    );
    file.metadata["revalidation"] = serde_json::json!({
        "episodes": opts.final_episodes,
        "success_rate": w.success,
        "mean_return": w.mean_return,
        "finalists": scores.len(),
    });
    if team.is_root() {
        file.save(run.path("best.json"))?;
    }
    Ok((win, w))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finalists_keep_the_best_k_validations_in_order() {
        let mut p = Vec::new();
        for (it, v) in [
            (1, (0.2, -500.0)),
            (2, (0.5, -300.0)),
            (3, (0.2, -400.0)),
            (4, (0.1, 0.0)),
            (5, (0.5, -350.0)),
        ] {
            offer(&mut p, 3, it, &[it as f64], v);
        }
        let its: Vec<usize> = p.iter().map(|f| f.iteration).collect();
        // Success first, return breaks ties; iteration 1 and 4 fall out.
        assert_eq!(its, vec![2, 5, 3]);
        assert_eq!(p[1].params, vec![5.0]);
        offer(&mut p, 0, 6, &[6.0], (1.0, 0.0));
        assert_eq!(p.len(), 3, "k = 0 keeps nothing new");
    }
}
