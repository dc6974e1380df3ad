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

use crate::state::{bits, check_len, json_state_io, JsonState};
use crate::strategy::{
    argmin, centred_ranks, check_fitness, check_popsize, check_positive, check_start, noises,
    perturbation_seeds, rms, AskTell, EsError,
};
use serde::{Deserialize, Serialize};

/// PGPE's hyper-parameters beyond population, initial σ and seed (the
/// authors' values; `forage train` takes each as a flag, its default read
/// from here).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
#[serde(default)]
pub struct PgpeParams {
    /// PGPE: ClipUp's maximum speed (the norm of one step of the mean).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = PgpeParams::default().max_speed))]
    pub max_speed: f64,
    /// PGPE: ClipUp's step size (default: --max-speed / 2, the authors' advice).
    #[cfg_attr(feature = "clap", arg(long))]
    pub center_lr: Option<f64>,
    /// PGPE: ClipUp's momentum (the authors: 0.9).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = PgpeParams::default().momentum))]
    pub momentum: f64,
    /// PGPE: learning rate of the standard deviations (the authors: 0.1).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = PgpeParams::default().stdev_lr))]
    pub stdev_lr: f64,
    /// PGPE: largest relative change of a standard deviation per generation (0.2).
    #[cfg_attr(feature = "clap", arg(long, default_value_t = PgpeParams::default().stdev_max_change))]
    pub stdev_max_change: f64,
}

impl Default for PgpeParams {
    fn default() -> Self {
        PgpeParams {
            max_speed: 0.7,
            center_lr: None,
            momentum: 0.9,
            stdev_lr: 0.1,
            stdev_max_change: 0.2,
        }
    }
}

impl PgpeParams {
    /// α as used: `center_lr`, or v_max / 2.
    pub fn step_size(&self) -> f64 {
        self.center_lr.unwrap_or(self.max_speed / 2.0)
    }
}

/// Options of [`Pgpe::new`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PgpeOptions {
    /// Population λ: candidates per generation, an even number (mirrored pairs).
    pub popsize: usize,
    /// Initial standard deviation of every coordinate.
    pub stdev_init: f64,
    /// Seed of the perturbations.
    pub seed: u64,
    /// ClipUp's and σ's rates.
    #[serde(flatten)]
    pub params: PgpeParams,
}

impl Default for PgpeOptions {
    fn default() -> Self {
        PgpeOptions {
            popsize: 200,
            stdev_init: 0.02,
            seed: 0,
            params: PgpeParams::default(),
        }
    }
}

/// An ask/tell PGPE with ClipUp. Its serde form is its state file (the
/// layout of the files written before issue #32).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Pgpe {
    #[serde(rename = "options")]
    opts: PgpeOptions,
    generation: u64,
    #[serde(with = "bits::vec")]
    mu: Vec<f64>,
    #[serde(with = "bits::vec")]
    stdev: Vec<f64>,
    #[serde(with = "bits::vec")]
    velocity: Vec<f64>,
    #[serde(with = "bits::vec")]
    best_x: Vec<f64>,
    #[serde(with = "bits")]
    best_f: f64,
}

impl JsonState for Pgpe {
    const FORMAT: &'static str = "forage-pgpe-state";

    fn check(&self) -> Result<(), String> {
        check_options(&self.opts).map_err(|e| e.to_string())?;
        let n = self.mu.len();
        check_start(&self.mu).map_err(|e| e.to_string())?;
        check_len(&self.stdev, n, "stdev")?;
        if let Some(i) = self.stdev.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
            return Err(format!("stdev[{i}] = {} is not positive", self.stdev[i]));
        }
        check_len(&self.velocity, n, "velocity")?;
        check_len(&self.best_x, n, "best_x")
    }
}

fn check_options(o: &PgpeOptions) -> Result<(), EsError> {
    let p = &o.params;
    check_popsize(o.popsize)?;
    check_positive("stdev_init", o.stdev_init)?;
    check_positive("max_speed", p.max_speed)?;
    check_positive("center_lr", p.step_size())?;
    check_positive("stdev_lr", p.stdev_lr)?;
    check_positive("stdev_max_change", p.stdev_max_change)?;
    if !(0.0..1.0).contains(&p.momentum) {
        return Err(EsError::Invalid(format!(
            "momentum must be in [0, 1), got {}",
            p.momentum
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
        perturbation_seeds(self.opts.seed, self.generation, self.opts.popsize / 2)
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
}

json_state_io!(Pgpe);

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
            self.opts.params.step_size(),
            self.opts.params.momentum,
            self.opts.params.max_speed,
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
        let (lr, cap) = (self.opts.params.stdev_lr, self.opts.params.stdev_max_change);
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
        rms(&self.stdev)
    }

    fn mirrored(&self) -> bool {
        true
    }
}
