//! Scoring parameter vectors on episodes: what every trainer's selection and
//! validation rests on.
use rayon::prelude::*;

use super::randomize::EnvSource;
use crate::driver::MlpDriver;
use crate::episode::run_episode;
use crate::policy::Mlp;
use crate::task::EpisodeStats;

/// Score candidates: every candidate on the same `seeds`, in parallel over
/// (candidate, episode) pairs, results in index order.
pub fn score(
    envs: &EnvSource,
    sizes: &[usize],
    candidates: &[Vec<f64>],
    seeds: &[u64],
) -> Vec<Vec<EpisodeStats>> {
    let each = vec![seeds.to_vec(); candidates.len()];
    score_each(envs, sizes, candidates, &each)
}

/// Score candidate `c` on `seeds[c]`, in parallel over (candidate, episode)
/// pairs, results in index order.
pub fn score_each(
    envs: &EnvSource,
    sizes: &[usize],
    candidates: &[Vec<f64>],
    seeds: &[Vec<u64>],
) -> Vec<Vec<EpisodeStats>> {
    let jobs: Vec<(usize, usize)> = (0..candidates.len())
        .flat_map(|c| (0..seeds[c].len()).map(move |e| (c, e)))
        .collect();
    let results: Vec<EpisodeStats> = jobs
        .par_iter()
        .map(|&(c, e)| {
            let mut mlp = Mlp::new(sizes);
            mlp.set_flat(&candidates[c]);
            let mut driver = MlpDriver::new(mlp, None).expect("sizes match the task");
            let seed = seeds[c][e];
            let mut env = envs.env(seed);
            run_episode(&mut env, &mut driver, seed, None)
        })
        .collect();
    let mut out = Vec::with_capacity(candidates.len());
    let mut rest = results.as_slice();
    for s in seeds {
        let (head, tail) = rest.split_at(s.len());
        out.push(head.to_vec());
        rest = tail;
    }
    out
}

/// (success rate, mean return) of some episodes: what a validation scores.
pub fn success_and_return(st: &[EpisodeStats]) -> (f64, f64) {
    let s = crate::episode::Summary::of(st);
    (s.success_rate, s.mean_return)
}

/// (success, return) ordering of validation results: higher success wins, then
/// higher return.
pub fn better_validation(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 > b.0 || (a.0 == b.0 && a.1 > b.1)
}
