//! OpenAI-ES (Salimans, Ho, Chen, Sidor & Sutskever 2017, *Evolution
//! Strategies as a Scalable Alternative to Reinforcement Learning*), ask/tell,
//! minimising.
//!
//! - **Mirrored sampling**: candidates 2k and 2k + 1 are θ + σε_k and θ − σε_k.
//! - **Centred-rank fitness shaping** over the whole population
//!   ([`crate::strategy::centred_ranks`]).
//! - **Gradient** ĝ = Σ_k (u⁺_k − u⁻_k) ε_k / λ (as in the authors' code, not
//!   divided by σ: Adam is scale-free), then **Adam** on the mean with
//!   **weight decay** (L2 coefficient added to the descent direction).
//! - **Seed sharing**: ε_k is regenerated from [`OpenAiEs::perturbation_seeds`]
//!   in `tell` and never stored, so workers of a distributed run need to
//!   exchange only seeds and fitness values.
//!
//! σ is fixed, as in the paper. Everything is a function of the seed and the
//! fitness values told: the result does not depend on the thread count.

use crate::state::{bits, check_len, json_state_io, JsonState};
use crate::strategy::{
    argmin, centred_ranks, check_fitness, check_popsize, check_positive, check_start, noises,
    perturbation_seeds, Adam, AskTell, EsError,
};
use serde::{Deserialize, Serialize};

/// OpenAI-ES's hyper-parameters beyond population, σ and seed (the paper's
/// values; `forage train` takes each as a flag, its default read from here).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct OpenAiEsParams {
    /// ES: Adam's learning rate (the paper: 0.01; the flag is --lr, shared with PPO).
    #[cfg_attr(feature = "clap", arg(skip = OpenAiEsParams::default().learning_rate))]
    pub learning_rate: f64,
    /// ES: L2 weight decay on the mean (the paper: 0.005).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = OpenAiEsParams::default().weight_decay))]
    pub weight_decay: f64,
}

impl Default for OpenAiEsParams {
    fn default() -> Self {
        OpenAiEsParams {
            learning_rate: 0.01,
            weight_decay: 0.005,
        }
    }
}

/// Options of [`OpenAiEs::new`] (the defaults are the paper's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OpenAiEsOptions {
    /// Population λ: candidates per generation, an even number (mirrored pairs).
    pub popsize: usize,
    /// Noise standard deviation σ (the paper: 0.02).
    pub sigma: f64,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Learning rate and weight decay.
    #[serde(flatten)]
    pub params: OpenAiEsParams,
}

impl Default for OpenAiEsOptions {
    fn default() -> Self {
        OpenAiEsOptions {
            popsize: 200,
            sigma: 0.02,
            seed: 0,
            params: OpenAiEsParams::default(),
        }
    }
}

/// Adam's ε (the authors' value).
const ADAM_EPS: f64 = 1e-8;

/// An ask/tell OpenAI-ES. Its serde form is its state file (the layout of
/// the files written before issue #32).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OpenAiEs {
    #[serde(rename = "options")]
    opts: OpenAiEsOptions,
    generation: u64,
    #[serde(with = "bits::vec")]
    theta: Vec<f64>,
    #[serde(flatten)]
    adam: Adam,
    #[serde(with = "bits::vec")]
    best_x: Vec<f64>,
    #[serde(with = "bits")]
    best_f: f64,
}

impl JsonState for OpenAiEs {
    const FORMAT: &'static str = "forage-openai-es-state";

    fn check(&self) -> Result<(), String> {
        check_options(&self.opts).map_err(|e| e.to_string())?;
        let n = self.theta.len();
        check_start(&self.theta).map_err(|e| e.to_string())?;
        check_len(&self.adam.m, n, "adam_m")?;
        check_len(&self.adam.v, n, "adam_v")?;
        check_len(&self.best_x, n, "best_x")
    }
}

impl OpenAiEs {
    /// A new search starting from `x0`.
    pub fn new(x0: Vec<f64>, opts: OpenAiEsOptions) -> Result<OpenAiEs, EsError> {
        check_start(&x0)?;
        check_options(&opts)?;
        let n = x0.len();
        Ok(OpenAiEs {
            opts,
            best_x: x0.clone(),
            theta: x0,
            adam: Adam::new(n),
            generation: 0,
            best_f: f64::INFINITY,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &OpenAiEsOptions {
        &self.opts
    }

    /// The seeds of the pending generation's λ/2 perturbations: ε_k =
    /// [`crate::strategy::noise`]`(seeds[k], n)`.
    pub fn perturbation_seeds(&self) -> Vec<u64> {
        perturbation_seeds(self.opts.seed, self.generation, self.opts.popsize / 2)
    }

    /// Best candidate ever told and its fitness (`f = ∞` before the first `tell`).
    pub fn best(&self) -> (&[f64], f64) {
        (&self.best_x, self.best_f)
    }
}

json_state_io!(OpenAiEs);

fn check_options(o: &OpenAiEsOptions) -> Result<(), EsError> {
    check_popsize(o.popsize)?;
    check_positive("sigma", o.sigma)?;
    check_positive("learning rate", o.params.learning_rate)?;
    if !(o.params.weight_decay.is_finite() && o.params.weight_decay >= 0.0) {
        return Err(EsError::Invalid(format!(
            "weight decay must be ≥ 0, got {}",
            o.params.weight_decay
        )));
    }
    Ok(())
}

impl AskTell for OpenAiEs {
    type Error = EsError;

    fn dim(&self) -> usize {
        self.theta.len()
    }

    fn popsize(&self) -> usize {
        self.opts.popsize
    }

    fn ask(&mut self) -> Vec<Vec<f64>> {
        let s = self.opts.sigma;
        let eps = noises(&self.perturbation_seeds(), self.theta.len());
        let mut pop = Vec::with_capacity(self.opts.popsize);
        for e in &eps {
            pop.push(self.theta.iter().zip(e).map(|(t, x)| t + s * x).collect());
            pop.push(self.theta.iter().zip(e).map(|(t, x)| t - s * x).collect());
        }
        pop
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), EsError> {
        check_fitness(fitness, self.opts.popsize)?;
        let n = self.theta.len();
        let lambda = self.opts.popsize;
        let eps = noises(&self.perturbation_seeds(), n);
        let b = argmin(fitness);
        if fitness[b] < self.best_f {
            let s = if b.is_multiple_of(2) { 1.0 } else { -1.0 } * self.opts.sigma;
            for ((x, t), e) in self.best_x.iter_mut().zip(&self.theta).zip(&eps[b / 2]) {
                *x = t + s * e;
            }
            self.best_f = fitness[b];
        }
        let u = centred_ranks(fitness);
        // Ascent direction on the utilities, summed in pair order.
        let mut g = vec![0.0; n];
        for (k, e) in eps.iter().enumerate() {
            let w = (u[2 * k] - u[2 * k + 1]) / lambda as f64;
            for (gi, ei) in g.iter_mut().zip(e) {
                *gi += w * ei;
            }
        }
        // Adam descends: the negative gradient plus the weight decay.
        let wd = self.opts.params.weight_decay;
        for (gi, ti) in g.iter_mut().zip(&self.theta) {
            *gi = -*gi + wd * ti;
        }
        self.adam.step(
            &mut self.theta,
            &g,
            self.opts.params.learning_rate,
            ADAM_EPS,
        );
        self.generation += 1;
        Ok(())
    }

    fn mean(&self) -> &[f64] {
        &self.theta
    }

    fn generation(&self) -> u64 {
        self.generation
    }

    fn step_size(&self) -> f64 {
        self.opts.sigma
    }

    fn mirrored(&self) -> bool {
        true
    }
}
