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

use crate::strategy::{
    argmin, bad_state, centred_ranks, check_fitness, check_popsize, check_positive, check_start,
    from_bits, load_state, noises, perturbation_seed, save_state, to_bits, Adam, AskTell, EsError,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Options of [`OpenAiEs::new`] (the defaults are the paper's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OpenAiEsOptions {
    /// Population λ: candidates per generation, an even number (mirrored pairs).
    pub popsize: usize,
    /// Noise standard deviation σ (the paper: 0.02).
    pub sigma: f64,
    /// Adam learning rate (the paper: 0.01).
    pub learning_rate: f64,
    /// L2 weight decay coefficient (the paper: 0.005).
    pub weight_decay: f64,
    /// Seed of the perturbations.
    pub seed: u64,
}

impl Default for OpenAiEsOptions {
    fn default() -> Self {
        OpenAiEsOptions {
            popsize: 200,
            sigma: 0.02,
            learning_rate: 0.01,
            weight_decay: 0.005,
            seed: 0,
        }
    }
}

/// Adam's ε (the authors' value).
const ADAM_EPS: f64 = 1e-8;

/// An ask/tell OpenAI-ES.
#[derive(Clone, Debug)]
pub struct OpenAiEs {
    opts: OpenAiEsOptions,
    theta: Vec<f64>,
    adam: Adam,
    generation: u64,
    best_x: Vec<f64>,
    best_f: f64,
}

const FORMAT: &str = "forage-openai-es-state";

/// The state file's content.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    format: String,
    options: OpenAiEsOptions,
    generation: u64,
    theta: Vec<u64>,
    adam_m: Vec<u64>,
    adam_v: Vec<u64>,
    adam_t: u64,
    best_x: Vec<u64>,
    best_f: u64,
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
        (0..self.opts.popsize / 2)
            .map(|k| perturbation_seed(self.opts.seed, self.generation, k))
            .collect()
    }

    /// Best candidate ever told and its fitness (`f = ∞` before the first `tell`).
    pub fn best(&self) -> (&[f64], f64) {
        (&self.best_x, self.best_f)
    }

    /// Write the whole state to `path` (JSON, atomically); [`OpenAiEs::load`]
    /// continues bit-identically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), EsError> {
        save_state(
            path.as_ref(),
            &State {
                format: FORMAT.into(),
                options: self.opts.clone(),
                generation: self.generation,
                theta: to_bits(&self.theta),
                adam_m: to_bits(&self.adam.m),
                adam_v: to_bits(&self.adam.v),
                adam_t: self.adam.t,
                best_x: to_bits(&self.best_x),
                best_f: self.best_f.to_bits(),
            },
        )
    }

    /// Read a state written by [`OpenAiEs::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<OpenAiEs, EsError> {
        let path = path.as_ref();
        let s: State = load_state(path, FORMAT)?;
        let bad = |m: String| bad_state(path, FORMAT, m);
        check_options(&s.options).map_err(|e| bad(e.to_string()))?;
        let n = s.theta.len();
        let theta = from_bits(&s.theta, n, "theta").map_err(bad)?;
        check_start(&theta).map_err(|e| bad(e.to_string()))?;
        let adam = Adam {
            m: from_bits(&s.adam_m, n, "adam_m").map_err(bad)?,
            v: from_bits(&s.adam_v, n, "adam_v").map_err(bad)?,
            t: s.adam_t,
        };
        Ok(OpenAiEs {
            opts: s.options,
            theta,
            adam,
            generation: s.generation,
            best_x: from_bits(&s.best_x, n, "best_x").map_err(bad)?,
            best_f: f64::from_bits(s.best_f),
        })
    }
}

fn check_options(o: &OpenAiEsOptions) -> Result<(), EsError> {
    check_popsize(o.popsize)?;
    check_positive("sigma", o.sigma)?;
    check_positive("learning rate", o.learning_rate)?;
    if !(o.weight_decay.is_finite() && o.weight_decay >= 0.0) {
        return Err(EsError::Invalid(format!(
            "weight decay must be ≥ 0, got {}",
            o.weight_decay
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
        let wd = self.opts.weight_decay;
        for (gi, ti) in g.iter_mut().zip(&self.theta) {
            *gi = -*gi + wd * ti;
        }
        self.adam
            .step(&mut self.theta, &g, self.opts.learning_rate, ADAM_EPS);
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
