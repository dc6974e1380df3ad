//! SNES, the separable natural evolution strategy (Schaul, Glasmachers &
//! Schmidhuber 2011, *High dimensions and heavy tails for natural evolution
//! strategies*; Wierstra et al. 2014, *Natural Evolution Strategies*, JMLR
//! 15, Algorithm 6), ask/tell, minimising.
//!
//! - Search distribution N(μ, diag σ²); candidate k is μ + σ ∘ z_k with z_k
//!   regenerated from a per-candidate seed (like [`crate::OpenAiEs`], only
//!   seeds and fitness values would need to travel).
//! - **Rank-based utilities** (Wierstra et al. 2014, §3.1): the k-th best of λ
//!   gets u_k = max(0, ln(λ/2 + 1) − ln k) / Σ_j max(0, ln(λ/2 + 1) − ln j) − 1/λ,
//!   so the update depends only on the order and sums to zero.
//! - **Natural gradient steps**: μ ← μ + η_μ · σ ∘ Σ_k u_k z_k and
//!   σ ← σ ∘ exp(η_σ/2 · Σ_k u_k (z_k² − 1)).
//!
//! Linear time and memory in n, like sep-CMA-ES, with no evolution paths.
//! Deterministic for a seed, whatever the thread count.

use crate::state::{bits, check_len, json_state_io, JsonState};
use crate::strategy::{
    argmin, check_fitness, check_positive, check_start, noise, noises, perturbation_seeds, rms,
    AskTell, EsError,
};
use serde::{Deserialize, Serialize};

/// SNES's learning rates (Wierstra et al. 2014, Table 1; `forage train`
/// takes each as a flag, its default read from here).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct SnesParams {
    /// SNES: learning rate of the mean η_μ (Wierstra et al.: 1).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = SnesParams::default().mean_lr))]
    pub mean_lr: f64,
    /// SNES: learning rate of the standard deviations η_σ (default:
    /// (3 + ln n) / (5 √n), Wierstra et al.'s; 0.033 at n = 4,803).
    #[cfg_attr(feature = "clap", arg(long))]
    pub sigma_lr: Option<f64>,
}

impl Default for SnesParams {
    fn default() -> Self {
        SnesParams {
            mean_lr: 1.0,
            sigma_lr: None,
        }
    }
}

impl SnesParams {
    /// η_σ as used at dimension `n`: `sigma_lr`, or (3 + ln n) / (5 √n).
    pub fn sigma_lr_at(&self, n: usize) -> f64 {
        let n = n.max(1) as f64;
        self.sigma_lr.unwrap_or((3.0 + n.ln()) / (5.0 * n.sqrt()))
    }
}

/// Options of [`Snes::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SnesOptions {
    /// Population λ (at least 2); `None` = 4 + ⌊3 ln n⌋ (Wierstra et al.;
    /// 29 at the paper's n = 4,803).
    pub popsize: Option<usize>,
    /// Initial standard deviation of every coordinate. The papers scale it to
    /// the problem; `forage train` starts at 0.1, CMA-ES's σ₀.
    pub sigma_init: f64,
    /// Seed of the candidates' noise.
    pub seed: u64,
    /// The learning rates.
    #[serde(flatten)]
    pub params: SnesParams,
}

impl Default for SnesOptions {
    fn default() -> Self {
        SnesOptions {
            popsize: None,
            sigma_init: 0.1,
            seed: 0,
            params: SnesParams::default(),
        }
    }
}

/// The textbook population at dimension `n`: 4 + ⌊3 ln n⌋ (as CMA-ES's).
pub fn default_popsize(n: usize) -> usize {
    4 + (3.0 * (n.max(1) as f64).ln()).floor() as usize
}

/// An ask/tell SNES. Its serde form is its state file.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Snes {
    #[serde(rename = "options")]
    opts: SnesOptions,
    /// λ as used (`opts.popsize` or the textbook value).
    lambda: usize,
    generation: u64,
    #[serde(with = "bits::vec")]
    mu: Vec<f64>,
    #[serde(with = "bits::vec")]
    sigma: Vec<f64>,
    #[serde(with = "bits::vec")]
    best_x: Vec<f64>,
    #[serde(with = "bits")]
    best_f: f64,
}

impl JsonState for Snes {
    const FORMAT: &'static str = "forage-snes-state";

    fn check(&self) -> Result<(), String> {
        check_options(&self.opts, self.lambda).map_err(|e| e.to_string())?;
        let n = self.mu.len();
        check_start(&self.mu).map_err(|e| e.to_string())?;
        check_len(&self.sigma, n, "sigma")?;
        if let Some(i) = self.sigma.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(format!("sigma[{i}] = {} is not positive", self.sigma[i]));
        }
        check_len(&self.best_x, n, "best_x")
    }
}

fn check_options(o: &SnesOptions, lambda: usize) -> Result<(), EsError> {
    if lambda < 2 {
        return Err(EsError::Invalid(format!(
            "popsize must be at least 2, got {lambda}"
        )));
    }
    check_positive("sigma_init", o.sigma_init)?;
    check_positive("mean_lr", o.params.mean_lr)?;
    if let Some(lr) = o.params.sigma_lr {
        check_positive("sigma_lr", lr)?;
    }
    Ok(())
}

/// The utilities of λ ranked candidates, best first (Wierstra et al. 2014).
fn rank_utilities(lambda: usize) -> Vec<f64> {
    let top = (lambda as f64 / 2.0 + 1.0).ln();
    let raw: Vec<f64> = (1..=lambda)
        .map(|k| (top - (k as f64).ln()).max(0.0))
        .collect();
    let sum: f64 = raw.iter().sum();
    raw.iter().map(|r| r / sum - 1.0 / lambda as f64).collect()
}

impl Snes {
    /// A new search centred on `x0`.
    pub fn new(x0: Vec<f64>, opts: SnesOptions) -> Result<Snes, EsError> {
        check_start(&x0)?;
        let n = x0.len();
        let lambda = opts.popsize.unwrap_or_else(|| default_popsize(n));
        check_options(&opts, lambda)?;
        Ok(Snes {
            sigma: vec![opts.sigma_init; n],
            opts,
            lambda,
            best_x: x0.clone(),
            mu: x0,
            generation: 0,
            best_f: f64::INFINITY,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &SnesOptions {
        &self.opts
    }

    /// The per-coordinate standard deviations σ.
    pub fn stdev(&self) -> &[f64] {
        &self.sigma
    }

    /// Best candidate ever told and its fitness (`f = ∞` before the first `tell`).
    pub fn best(&self) -> (&[f64], f64) {
        (&self.best_x, self.best_f)
    }

    /// The seeds of the pending generation's λ candidates: z_k =
    /// [`crate::strategy::noise`]`(seeds[k], n)`.
    pub fn perturbation_seeds(&self) -> Vec<u64> {
        perturbation_seeds(self.opts.seed, self.generation, self.lambda)
    }
}

json_state_io!(Snes);

impl AskTell for Snes {
    type Error = EsError;

    fn dim(&self) -> usize {
        self.mu.len()
    }

    fn popsize(&self) -> usize {
        self.lambda
    }

    fn ask(&mut self) -> Vec<Vec<f64>> {
        noises(&self.perturbation_seeds(), self.mu.len())
            .iter()
            .map(|z| {
                self.mu
                    .iter()
                    .zip(&self.sigma)
                    .zip(z)
                    .map(|((m, s), z)| m + s * z)
                    .collect()
            })
            .collect()
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), EsError> {
        check_fitness(fitness, self.lambda)?;
        let n = self.mu.len();
        let seeds = self.perturbation_seeds();
        let b = argmin(fitness);
        if fitness[b] < self.best_f {
            let z = noise(seeds[b], n);
            for (((x, m), s), z) in self
                .best_x
                .iter_mut()
                .zip(&self.mu)
                .zip(&self.sigma)
                .zip(&z)
            {
                *x = m + s * z;
            }
            self.best_f = fitness[b];
        }
        // Rank: best first, NaN last, ties in candidate order (deterministic).
        let key = |f: f64| if f.is_nan() { f64::INFINITY } else { f };
        let mut order: Vec<usize> = (0..self.lambda).collect();
        order.sort_by(|&a, &b| key(fitness[a]).total_cmp(&key(fitness[b])));
        let util = rank_utilities(self.lambda);
        let mut u = vec![0.0; self.lambda];
        for (rank, &k) in order.iter().enumerate() {
            u[k] = util[rank];
        }
        let z = noises(&seeds, n);
        // Both gradients summed in candidate order.
        let (mut g_mu, mut g_sd) = (vec![0.0; n], vec![0.0; n]);
        for (zk, &uk) in z.iter().zip(&u) {
            for i in 0..n {
                g_mu[i] += uk * zk[i];
                g_sd[i] += uk * (zk[i] * zk[i] - 1.0);
            }
        }
        let (lr_mu, lr_sd) = (self.opts.params.mean_lr, self.opts.params.sigma_lr_at(n));
        for i in 0..n {
            self.mu[i] += lr_mu * self.sigma[i] * g_mu[i];
            self.sigma[i] *= (0.5 * lr_sd * g_sd[i]).exp();
        }
        self.generation += 1;
        Ok(())
    }

    fn mean(&self) -> &[f64] {
        &self.mu
    }

    fn generation(&self) -> u64 {
        self.generation
    }

    fn step_size(&self) -> f64 {
        rms(&self.sigma)
    }

    fn mirrored(&self) -> bool {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utilities_rank_the_best_highest_and_sum_to_zero() {
        let u = rank_utilities(10);
        assert!(u.windows(2).all(|w| w[0] >= w[1]), "{u:?}");
        assert!(u.iter().sum::<f64>().abs() < 1e-12);
        // The worse half gets only the baseline −1/λ.
        assert!(u[5..].iter().all(|&x| (x + 0.1).abs() < 1e-12), "{u:?}");
    }

    #[test]
    fn the_defaults_are_the_papers_at_the_policys_size() {
        // The paper's network, 6-64-64-3: 4,803 parameters.
        assert_eq!(default_popsize(4803), 29);
        let lr = SnesParams::default().sigma_lr_at(4803);
        assert!((lr - 0.0331).abs() < 1e-4, "{lr}");
        let s = Snes::new(vec![0.0; 4803], SnesOptions::default()).unwrap();
        assert_eq!(s.popsize(), 29);
    }
}
