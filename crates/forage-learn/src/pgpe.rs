//! PGPE (Sehnke et al. 2010, *Parameter-exploring policy gradients*) with the
//! ClipUp optimiser (Toklu, Liskowski & Srivastava 2020, *ClipUp: a simple and
//! powerful optimizer for distribution-based policy evolution*), ask/tell,
//! minimising. The update follows the authors' `pgpelib`.
//!
//! - Search distribution N(μ, diag σ²), sampled in **mirrored pairs**
//!   μ ± δ_k with δ_k = σ ∘ ε_k, ε_k regenerated from a per-pair seed (as in
//!   [`crate::OpenAiEs`], only seeds and fitness values need to travel).
//! - **Centred-rank** utilities u; with b their mean (0),
//!   g_μ = Σ_k (u⁺_k − u⁻_k)/2 · δ_k / K and
//!   g_σ = Σ_k ((u⁺_k + u⁻_k)/2 − b) · (δ_k² − σ²)/σ / K over the K pairs.
//! - **ClipUp** on μ: v ← m·v + α·g_μ/‖g_μ‖, v clipped to ‖v‖ ≤ v_max,
//!   μ ← μ + v. The normalised gradient makes the step independent of the
//!   fitness scale; the clip bounds it.
//! - σ ← σ + η_σ·g_σ, each coordinate's change bounded to a fraction of it.
//!
//! Deterministic for a seed, whatever the thread count.

use crate::strategy::{
    argmin, bad_state, centred_ranks, check_fitness, check_popsize, check_positive, check_start,
    from_bits, load_state, noises, perturbation_seed, save_state, to_bits, AskTell, EsError,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Options of [`Pgpe::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PgpeOptions {
    /// Population λ: candidates per generation, an even number (mirrored pairs).
    pub popsize: usize,
    /// Initial standard deviation of every coordinate.
    pub stdev_init: f64,
    /// ClipUp's maximum speed v_max (the norm of one step of μ).
    pub max_speed: f64,
    /// ClipUp's step size α; `None` = v_max / 2 (the authors' advice).
    pub center_lr: Option<f64>,
    /// ClipUp's momentum (the authors: 0.9).
    pub momentum: f64,
    /// Learning rate of σ (the authors: 0.1).
    pub stdev_lr: f64,
    /// Largest relative change of a coordinate's σ in one generation (0.2).
    pub stdev_max_change: f64,
    /// Seed of the perturbations.
    pub seed: u64,
}

impl Default for PgpeOptions {
    fn default() -> Self {
        PgpeOptions {
            popsize: 200,
            stdev_init: 0.02,
            max_speed: 0.7,
            center_lr: None,
            momentum: 0.9,
            stdev_lr: 0.1,
            stdev_max_change: 0.2,
            seed: 0,
        }
    }
}

impl PgpeOptions {
    /// α as used: `center_lr`, or v_max / 2.
    pub fn step_size(&self) -> f64 {
        self.center_lr.unwrap_or(self.max_speed / 2.0)
    }
}

/// An ask/tell PGPE with ClipUp.
#[derive(Clone, Debug)]
pub struct Pgpe {
    opts: PgpeOptions,
    mu: Vec<f64>,
    stdev: Vec<f64>,
    velocity: Vec<f64>,
    generation: u64,
    best_x: Vec<f64>,
    best_f: f64,
}

const FORMAT: &str = "forage-pgpe-state";

/// The state file's content.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct State {
    format: String,
    options: PgpeOptions,
    generation: u64,
    mu: Vec<u64>,
    stdev: Vec<u64>,
    velocity: Vec<u64>,
    best_x: Vec<u64>,
    best_f: u64,
}

fn check_options(o: &PgpeOptions) -> Result<(), EsError> {
    check_popsize(o.popsize)?;
    check_positive("stdev_init", o.stdev_init)?;
    check_positive("max_speed", o.max_speed)?;
    check_positive("center_lr", o.step_size())?;
    check_positive("stdev_lr", o.stdev_lr)?;
    check_positive("stdev_max_change", o.stdev_max_change)?;
    if !(0.0..1.0).contains(&o.momentum) {
        return Err(EsError::Invalid(format!(
            "momentum must be in [0, 1), got {}",
            o.momentum
        )));
    }
    Ok(())
}

impl Pgpe {
    /// A new search centred on `x0`.
    pub fn new(x0: Vec<f64>, opts: PgpeOptions) -> Result<Pgpe, EsError> {
        check_start(&x0)?;
        check_options(&opts)?;
        let n = x0.len();
        Ok(Pgpe {
            stdev: vec![opts.stdev_init; n],
            velocity: vec![0.0; n],
            opts,
            best_x: x0.clone(),
            mu: x0,
            generation: 0,
            best_f: f64::INFINITY,
        })
    }

    /// The options in use.
    pub fn options(&self) -> &PgpeOptions {
        &self.opts
    }

    /// The per-coordinate standard deviations σ.
    pub fn stdev(&self) -> &[f64] {
        &self.stdev
    }

    /// The seeds of the pending generation's λ/2 perturbations: δ_k = σ ∘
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

    /// The pending generation's δ_k.
    fn deltas(&self) -> Vec<Vec<f64>> {
        let mut d = noises(&self.perturbation_seeds(), self.mu.len());
        for dk in &mut d {
            for (x, s) in dk.iter_mut().zip(&self.stdev) {
                *x *= s;
            }
        }
        d
    }

    /// Write the whole state to `path` (JSON, atomically); [`Pgpe::load`]
    /// continues bit-identically.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), EsError> {
        save_state(
            path.as_ref(),
            &State {
                format: FORMAT.into(),
                options: self.opts.clone(),
                generation: self.generation,
                mu: to_bits(&self.mu),
                stdev: to_bits(&self.stdev),
                velocity: to_bits(&self.velocity),
                best_x: to_bits(&self.best_x),
                best_f: self.best_f.to_bits(),
            },
        )
    }

    /// Read a state written by [`Pgpe::save`].
    pub fn load(path: impl AsRef<Path>) -> Result<Pgpe, EsError> {
        let path = path.as_ref();
        let s: State = load_state(path, FORMAT)?;
        let bad = |m: String| bad_state(path, FORMAT, m);
        check_options(&s.options).map_err(|e| bad(e.to_string()))?;
        let n = s.mu.len();
        let mu = from_bits(&s.mu, n, "mu").map_err(bad)?;
        check_start(&mu).map_err(|e| bad(e.to_string()))?;
        let stdev = from_bits(&s.stdev, n, "stdev").map_err(bad)?;
        if let Some(i) = stdev.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(bad(format!("stdev[{i}] = {} is not positive", stdev[i])));
        }
        Ok(Pgpe {
            opts: s.options,
            mu,
            stdev,
            velocity: from_bits(&s.velocity, n, "velocity").map_err(bad)?,
            generation: s.generation,
            best_x: from_bits(&s.best_x, n, "best_x").map_err(bad)?,
            best_f: f64::from_bits(s.best_f),
        })
    }
}

impl AskTell for Pgpe {
    type Error = EsError;

    fn dim(&self) -> usize {
        self.mu.len()
    }

    fn popsize(&self) -> usize {
        self.opts.popsize
    }

    fn ask(&mut self) -> Vec<Vec<f64>> {
        let mut pop = Vec::with_capacity(self.opts.popsize);
        for d in &self.deltas() {
            pop.push(self.mu.iter().zip(d).map(|(m, x)| m + x).collect());
            pop.push(self.mu.iter().zip(d).map(|(m, x)| m - x).collect());
        }
        pop
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), EsError> {
        check_fitness(fitness, self.opts.popsize)?;
        let n = self.mu.len();
        let deltas = self.deltas();
        let b = argmin(fitness);
        if fitness[b] < self.best_f {
            let sign = if b.is_multiple_of(2) { 1.0 } else { -1.0 };
            for ((x, m), d) in self.best_x.iter_mut().zip(&self.mu).zip(&deltas[b / 2]) {
                *x = m + sign * d;
            }
            self.best_f = fitness[b];
        }
        let u = centred_ranks(fitness);
        let baseline = u.iter().sum::<f64>() / u.len() as f64;
        let pairs = deltas.len() as f64;
        let (mut g_mu, mut g_sd) = (vec![0.0; n], vec![0.0; n]);
        for (k, d) in deltas.iter().enumerate() {
            let (up, um) = (u[2 * k], u[2 * k + 1]);
            let (wm, ws) = (
                (up - um) / 2.0 / pairs,
                ((up + um) / 2.0 - baseline) / pairs,
            );
            for i in 0..n {
                g_mu[i] += wm * d[i];
                let s = self.stdev[i];
                g_sd[i] += ws * (d[i] * d[i] - s * s) / s;
            }
        }
        // ClipUp: a normalised gradient step with momentum, speed clipped.
        let norm = g_mu.iter().map(|x| x * x).sum::<f64>().sqrt();
        let (alpha, m, vmax) = (
            self.opts.step_size(),
            self.opts.momentum,
            self.opts.max_speed,
        );
        for (v, g) in self.velocity.iter_mut().zip(&g_mu) {
            let step = if norm > 0.0 { alpha * g / norm } else { 0.0 };
            *v = m * *v + step;
        }
        let speed = self.velocity.iter().map(|x| x * x).sum::<f64>().sqrt();
        if speed > vmax {
            for v in &mut self.velocity {
                *v *= vmax / speed;
            }
        }
        for (mu, v) in self.mu.iter_mut().zip(&self.velocity) {
            *mu += v;
        }
        let (lr, cap) = (self.opts.stdev_lr, self.opts.stdev_max_change);
        for (s, g) in self.stdev.iter_mut().zip(&g_sd) {
            let new = *s + lr * g;
            *s = new.clamp(*s * (1.0 - cap), *s * (1.0 + cap));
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
        (self.stdev.iter().map(|s| s * s).sum::<f64>() / self.stdev.len() as f64).sqrt()
    }

    fn mirrored(&self) -> bool {
        true
    }
}
