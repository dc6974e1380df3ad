//! What the evolution strategies share: the [`AskTell`] interface, centred-rank
//! fitness shaping, search noise regenerated from a seed and Adam (their
//! state files are [`crate::state`]'s).
//!
//! Every strategy minimises: `tell` takes fitness values where lower is
//! better, in the order `ask` returned the candidates (NaN = worst).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use std::path::PathBuf;

/// An ask/tell search over real vectors, minimising.
pub trait AskTell {
    /// The error `tell` reports (a fitness vector of the wrong length…).
    type Error: std::error::Error + Send + Sync + 'static;
    /// Dimension n.
    fn dim(&self) -> usize;
    /// Candidates per generation λ.
    fn popsize(&self) -> usize;
    /// The candidates of the next generation (`tell` refers to the last call).
    fn ask(&mut self) -> Vec<Vec<f64>>;
    /// Updates the search from the fitness of the last `ask`'s candidates.
    fn tell(&mut self, fitness: &[f64]) -> Result<(), Self::Error>;
    /// The search's current best guess (the distribution's centre).
    fn mean(&self) -> &[f64];
    /// Completed generations.
    fn generation(&self) -> u64;
    /// One number for the size of the search distribution, for logs: σ, or
    /// the root mean square of per-coordinate standard deviations.
    fn step_size(&self) -> f64;
    /// True when candidates 2k and 2k + 1 are a mirrored pair m ± δ_k (so
    /// the caller may score a pair on the same episodes).
    fn mirrored(&self) -> bool;
}

/// Errors of [`crate::OpenAiEs`] and [`crate::Pgpe`] and their state files.
#[derive(Debug, thiserror::Error)]
pub enum EsError {
    /// A bad argument (dimension, step size, population, fitness vector…).
    #[error("{0}")]
    Invalid(String),
    /// The state file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error (in the message, not a `source()`, so it prints once).
        error: std::io::Error,
    },
    /// The state file is malformed or belongs to another strategy.
    #[error("{path}: not a valid {format} state file: {message}")]
    State {
        /// The file.
        path: PathBuf,
        /// The format expected.
        format: &'static str,
        /// What is wrong.
        message: String,
    },
}

/// SplitMix64 finaliser: decorrelates seeds built from small integers.
pub(crate) fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of perturbation `k` of generation `generation` of a run seeded
/// `seed`: all a worker needs to rebuild that perturbation (Salimans et al.
/// 2017, so that only seeds and fitness values need to travel).
pub fn perturbation_seed(seed: u64, generation: u64, k: usize) -> u64 {
    mix(mix(mix(seed) ^ generation) ^ (k as u64 + 1))
}

/// The seeds of `count` perturbations of one generation: [`perturbation_seed`]
/// for k = 0..count.
pub fn perturbation_seeds(seed: u64, generation: u64, count: usize) -> Vec<u64> {
    (0..count)
        .map(|k| perturbation_seed(seed, generation, k))
        .collect()
}

/// Root mean square of `v`: the [`AskTell::step_size`] of a strategy with
/// per-coordinate standard deviations.
pub fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|s| s * s).sum::<f64>() / v.len() as f64).sqrt()
}

/// n standard normal draws from `seed`.
pub fn noise(seed: u64, n: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| StandardNormal.sample(&mut rng)).collect()
}

/// The noise vectors of `seeds`, built in parallel, returned in order.
pub(crate) fn noises(seeds: &[u64], n: usize) -> Vec<Vec<f64>> {
    seeds.par_iter().map(|&s| noise(s, n)).collect()
}

/// Centred-rank utilities of fitness values to *minimise* (Salimans et al.
/// 2017): the best gets +0.5, the worst −0.5, evenly spaced in between, so
/// the update depends only on the order, not on outliers. NaN ranks last;
/// ties keep the candidates' order (deterministic). A single value gets 0.
pub fn centred_ranks(fitness: &[f64]) -> Vec<f64> {
    let n = fitness.len();
    let key = |f: f64| if f.is_nan() { f64::INFINITY } else { f };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| key(fitness[a]).total_cmp(&key(fitness[b])));
    let mut u = vec![0.0; n];
    if n > 1 {
        for (rank, &i) in order.iter().enumerate() {
            u[i] = 0.5 - rank as f64 / (n - 1) as f64;
        }
    }
    u
}

/// The index of the lowest fitness (NaN counts as worst; the first on ties).
pub(crate) fn argmin(fitness: &[f64]) -> usize {
    let key = |f: f64| if f.is_nan() { f64::INFINITY } else { f };
    let mut best = 0;
    for (i, &f) in fitness.iter().enumerate() {
        if key(f) < key(fitness[best]) {
            best = i;
        }
    }
    best
}

/// A start point must be non-empty and finite.
pub(crate) fn check_start(x0: &[f64]) -> Result<(), EsError> {
    if x0.is_empty() {
        return Err(EsError::Invalid("the start point is empty".into()));
    }
    if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
        return Err(EsError::Invalid(format!("start point [{i}] is not finite")));
    }
    Ok(())
}

/// A population of mirrored pairs: even and at least 2.
pub(crate) fn check_popsize(popsize: usize) -> Result<(), EsError> {
    if popsize < 2 || !popsize.is_multiple_of(2) {
        return Err(EsError::Invalid(format!(
            "popsize must be even and at least 2 (mirrored pairs), got {popsize}"
        )));
    }
    Ok(())
}

/// `x` must be a positive finite number.
pub(crate) fn check_positive(what: &str, x: f64) -> Result<(), EsError> {
    if !(x.is_finite() && x > 0.0) {
        return Err(EsError::Invalid(format!(
            "{what} must be positive, got {x}"
        )));
    }
    Ok(())
}

/// Checks a fitness vector's length against the population.
pub(crate) fn check_fitness(fitness: &[f64], popsize: usize) -> Result<(), EsError> {
    if fitness.len() != popsize {
        return Err(EsError::Invalid(format!(
            "tell: {} fitness values for a population of {popsize}",
            fitness.len()
        )));
    }
    Ok(())
}

/// Adam (Kingma & Ba 2015) over one flat parameter vector, β₁ = 0.9,
/// β₂ = 0.999; PPO's and OpenAI-ES's optimiser. Its serde names are
/// OpenAI-ES's state-file fields (it is flattened into that file).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub(crate) struct Adam {
    #[serde(rename = "adam_m", with = "crate::bits::vec")]
    pub(crate) m: Vec<f64>,
    #[serde(rename = "adam_v", with = "crate::bits::vec")]
    pub(crate) v: Vec<f64>,
    #[serde(rename = "adam_t")]
    pub(crate) t: u64,
}

impl Adam {
    pub(crate) fn new(n: usize) -> Self {
        Adam {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    /// One step against `grad` (descent) with learning rate `lr`.
    pub(crate) fn step(&mut self, params: &mut [f64], grad: &[f64], lr: f64, eps: f64) {
        let (b1, b2) = (0.9f64, 0.999f64);
        self.t += 1;
        let bc1 = 1.0 - b1.powi(self.t as i32);
        let bc2 = 1.0 - b2.powi(self.t as i32);
        for i in 0..params.len() {
            self.m[i] = b1 * self.m[i] + (1.0 - b1) * grad[i];
            self.v[i] = b2 * self.v[i] + (1.0 - b2) * grad[i] * grad[i];
            let mhat = self.m[i] / bc1;
            let vhat = self.v[i] / bc2;
            params[i] -= lr * mhat / (vhat.sqrt() + eps);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centred_ranks_order_best_first_and_sum_to_zero() {
        let u = centred_ranks(&[3.0, 1.0, f64::NAN, 2.0, 0.0]);
        assert_eq!(u, vec![-0.25, 0.25, -0.5, 0.0, 0.5]);
        assert!(u.iter().sum::<f64>().abs() < 1e-12);
        assert_eq!(centred_ranks(&[7.0]), vec![0.0]);
        // Ties: the earlier candidate ranks first.
        assert_eq!(centred_ranks(&[1.0, 1.0]), vec![0.5, -0.5]);
    }

    #[test]
    fn noise_depends_on_the_seed_only() {
        assert_eq!(noise(9, 50), noise(9, 50));
        assert_ne!(noise(9, 50), noise(10, 50));
        assert_ne!(perturbation_seed(1, 0, 0), perturbation_seed(1, 1, 0));
        assert_ne!(perturbation_seed(1, 0, 0), perturbation_seed(1, 0, 1));
        assert_ne!(perturbation_seed(1, 0, 0), perturbation_seed(2, 0, 0));
        let seeds: Vec<u64> = (0..5).map(|k| perturbation_seed(3, 4, k)).collect();
        let a = noises(&seeds, 20);
        assert_eq!(a[3], noise(seeds[3], 20));
    }
}
