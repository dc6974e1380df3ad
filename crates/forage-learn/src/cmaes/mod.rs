//! CMA-ES, ask/tell, minimising.
//!
//! Follows N. Hansen, *The CMA Evolution Strategy: A Tutorial* (arXiv:1604.00772),
//! with its default strategy parameters: log-weights over all λ ranks, the
//! negative ones used in an "active" covariance update (as the tutorial and
//! pycma do by default), cumulative step-size adaptation (CSA) and the h_σ
//! stall of the rank-one path. Two covariance models:
//!
//! - [`CmaMode::Full`]: the full `n × n` covariance `C = B D² Bᵀ`. As in pycma,
//!   the eigendecomposition is *lazy*: it is redone only when more than
//!   `1 / ((c₁ + c_μ) n 10)` generations have passed since the last one; in
//!   between, candidates are sampled with the stale `B`, `D` (which only makes
//!   the sampling distribution lag slightly behind `C`).
//! - [`CmaMode::Sep`]: a diagonal `C` (sep-CMA-ES, Ros & Hansen 2008), with the
//!   learning rates c₁, c_μ multiplied by `(n + 2) / 3`.
//!
//! Everything is deterministic for a seed and independent of the number of
//! rayon threads: the big loops are split over rows or columns, and each
//! output element is always summed in the same order.
//!
//! Memory for `Full` at n = 4,803: `C` and `B` (n² f64 ≈ 185 MB each) plus a
//! temporary of the same size during the eigendecomposition; nothing of size
//! n² is allocated in an ordinary generation. Only C's lower triangle is kept
//! up to date (the upper one is never read).
//!
//! Layout: `cmaes/mod.rs` holds the options, the strategy parameters,
//! ask/tell and the linear algebra it needs; `cmaes/checkpoint.rs` the binary
//! checkpoint format ([`CmaEs::save`], [`CmaEs::save_with_basis`],
//! [`CmaEs::load`]). Benchmarks are in [`crate::bench`].

// Index loops mirror the tutorial's per-coordinate formulas.
#![allow(clippy::needless_range_loop)]

mod checkpoint;
#[cfg(test)]
mod tests;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Covariance model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum CmaMode {
    /// Full covariance with a lazy eigendecomposition.
    Full,
    /// Diagonal covariance (sep-CMA-ES).
    Sep,
}

/// Options of [`CmaEs::new`].
#[derive(Clone, Debug, PartialEq)]
pub struct CmaOptions {
    /// Population size λ; `None` = 4 + ⌊3 ln n⌋.
    pub popsize: Option<usize>,
    /// Covariance model.
    pub mode: CmaMode,
    /// Seed of the sampling RNG.
    pub seed: u64,
}

impl Default for CmaOptions {
    fn default() -> Self {
        CmaOptions {
            popsize: None,
            mode: CmaMode::Full,
            seed: 0,
        }
    }
}

/// Errors of the CMA-ES API and of checkpoint files.
#[derive(Debug, thiserror::Error)]
pub enum CmaError {
    /// A bad argument (dimension, step size, population, fitness vector…).
    #[error("CMA-ES: {0}")]
    Invalid(String),
    /// The checkpoint file could not be read or written.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error (in the message, deliberately not a `source()`: printing
        /// the chain with `{:#}` would repeat it).
        error: std::io::Error,
    },
    /// The checkpoint file is malformed.
    #[error("{path}: not a valid CMA-ES checkpoint: {message}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
}

/// Strategy parameters derived from n and λ (Hansen's tutorial, Table 1).
#[derive(Clone, Debug, PartialEq)]
pub struct StrategyParams {
    /// Dimension n.
    pub n: usize,
    /// Population size λ.
    pub lambda: usize,
    /// Number of parents μ = ⌊λ/2⌋.
    pub mu: usize,
    /// Recombination weights for all λ ranks: w₁ ≥ … ≥ w_μ > 0 summing to 1
    /// (mean update), then w_{μ+1} … w_λ ≤ 0 (active covariance update).
    pub weights: Vec<f64>,
    /// Variance-effective selection mass μ_eff = 1 / Σ wᵢ².
    pub mueff: f64,
    /// Learning rate of the step-size path.
    pub c_sigma: f64,
    /// Damping of the step size.
    pub d_sigma: f64,
    /// Learning rate of the rank-one path.
    pub c_c: f64,
    /// Rank-one learning rate (already scaled for sep mode).
    pub c1: f64,
    /// Rank-μ learning rate (already scaled for sep mode).
    pub cmu: f64,
    /// E‖N(0, I)‖.
    pub chi_n: f64,
    /// Generations between eigendecompositions in full mode.
    pub eigen_gap: u64,
}

impl StrategyParams {
    /// The tutorial's defaults for dimension `n`, population `lambda`, `mode`.
    pub fn new(n: usize, lambda: usize, mode: CmaMode) -> StrategyParams {
        let nf = n as f64;
        let mu = lambda / 2;
        // w'_i = ln((λ+1)/2) − ln i for all λ ranks: positive for the μ best,
        // zero or negative for the rest (the "active" update).
        let raw: Vec<f64> = (1..=lambda)
            .map(|i| ((lambda as f64 + 1.0) / 2.0).ln() - (i as f64).ln())
            .collect();
        let sum_sq = |v: &[f64]| -> (f64, f64) {
            (v.iter().sum::<f64>(), v.iter().map(|w| w * w).sum::<f64>())
        };
        let (pos_sum, pos_sq) = sum_sq(&raw[..mu]);
        let (neg_sum, neg_sq) = sum_sq(&raw[mu..]);
        let mueff = pos_sum * pos_sum / pos_sq;
        let mueff_neg = if neg_sq > 0.0 {
            neg_sum * neg_sum / neg_sq
        } else {
            0.0
        };
        let c_sigma = (mueff + 2.0) / (nf + mueff + 5.0);
        let d_sigma = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + c_sigma;
        let c_c = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let alpha_cov = 2.0;
        let mut c1 = alpha_cov / ((nf + 1.3).powi(2) + mueff);
        let mut cmu = (1.0 - c1).min(
            alpha_cov * (mueff - 2.0 + 1.0 / mueff)
                / ((nf + 2.0).powi(2) + alpha_cov * mueff / 2.0),
        );
        if mode == CmaMode::Sep {
            // Ros & Hansen 2008: a diagonal model has n, not n², degrees of
            // freedom, so it can learn (n + 2) / 3 times faster.
            let f = (nf + 2.0) / 3.0;
            c1 = (c1 * f).min(1.0);
            cmu = (cmu * f).min(1.0 - c1);
        }
        // Positive weights sum to 1; negative ones to −min(α⁻_μ, α⁻_μeff,
        // α⁻_posdef), the last keeping C positive definite.
        let alpha_neg = (1.0 + c1 / cmu)
            .min(1.0 + 2.0 * mueff_neg / (mueff + 2.0))
            .min((1.0 - c1 - cmu) / (nf * cmu))
            .max(0.0);
        let weights: Vec<f64> = raw
            .iter()
            .map(|&w| {
                if w >= 0.0 {
                    w / pos_sum
                } else {
                    alpha_neg * w / -neg_sum
                }
            })
            .collect();
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        let eigen_gap = ((1.0 / ((c1 + cmu) * nf * 10.0)).floor() as u64).max(1);
        StrategyParams {
            n,
            lambda,
            mu,
            weights,
            mueff,
            c_sigma,
            d_sigma,
            c_c,
            c1,
            cmu,
            chi_n,
            eigen_gap,
        }
    }
}

/// The covariance model's state.
#[derive(Clone, Debug, PartialEq)]
enum Cov {
    /// `c` column-major n×n; `b` column-major eigenvectors; `d` = √eigenvalues.
    Full {
        c: Vec<f64>,
        b: Vec<f64>,
        d: Vec<f64>,
    },
    /// Diagonal of C; `d` = √c.
    Sep { c: Vec<f64>, d: Vec<f64> },
}

/// Samples of the pending generation (between `ask` and `tell`).
#[derive(Clone, Debug, PartialEq)]
struct Pending {
    /// y_k = B D z_k, column k at `k * n`.
    y: Vec<f64>,
    /// The standard normal draws z_k, column k at `k * n`.
    z: Vec<f64>,
}

/// An ask/tell CMA-ES.
#[derive(Clone, Debug)]
pub struct CmaEs {
    params: StrategyParams,
    mode: CmaMode,
    seed: u64,
    rng: ChaCha8Rng,
    mean: Vec<f64>,
    sigma: f64,
    ps: Vec<f64>,
    pc: Vec<f64>,
    cov: Cov,
    generation: u64,
    evaluations: u64,
    eigen_generation: u64,
    eigen_count: u64,
    best_x: Vec<f64>,
    best_f: f64,
    pending: Option<Pending>,
}

/// Rows per parallel task in the n² loops (large enough to amortise rayon).
const ROW_BLOCK: usize = 256;

impl CmaEs {
    /// A new search around `x0` with step size `sigma0`.
    pub fn new(x0: Vec<f64>, sigma0: f64, opts: CmaOptions) -> Result<CmaEs, CmaError> {
        let n = x0.len();
        if n < 1 {
            return Err(CmaError::Invalid("x0 is empty".into()));
        }
        if let Some(i) = x0.iter().position(|v| !v.is_finite()) {
            return Err(CmaError::Invalid(format!("x0[{i}] is not finite")));
        }
        if !(sigma0.is_finite() && sigma0 > 0.0) {
            return Err(CmaError::Invalid(format!(
                "sigma0 must be positive, got {sigma0}"
            )));
        }
        let lambda = opts
            .popsize
            .unwrap_or(4 + (3.0 * (n as f64).ln()).floor() as usize);
        if lambda < 2 {
            return Err(CmaError::Invalid(format!(
                "popsize must be at least 2, got {lambda}"
            )));
        }
        let params = StrategyParams::new(n, lambda, opts.mode);
        let cov = match opts.mode {
            CmaMode::Full => {
                let mut c = vec![0.0; n * n];
                let mut b = vec![0.0; n * n];
                for i in 0..n {
                    c[i * n + i] = 1.0;
                    b[i * n + i] = 1.0;
                }
                Cov::Full {
                    c,
                    b,
                    d: vec![1.0; n],
                }
            }
            CmaMode::Sep => Cov::Sep {
                c: vec![1.0; n],
                d: vec![1.0; n],
            },
        };
        Ok(CmaEs {
            params,
            mode: opts.mode,
            seed: opts.seed,
            rng: ChaCha8Rng::seed_from_u64(opts.seed),
            best_x: x0.clone(),
            mean: x0,
            sigma: sigma0,
            ps: vec![0.0; n],
            pc: vec![0.0; n],
            cov,
            generation: 0,
            evaluations: 0,
            eigen_generation: 0,
            eigen_count: 0,
            best_f: f64::INFINITY,
            pending: None,
        })
    }

    /// Dimension n.
    pub fn dim(&self) -> usize {
        self.params.n
    }

    /// Population size λ.
    pub fn popsize(&self) -> usize {
        self.params.lambda
    }

    /// Covariance model.
    pub fn mode(&self) -> CmaMode {
        self.mode
    }

    /// The strategy parameters in use.
    pub fn strategy(&self) -> &StrategyParams {
        &self.params
    }

    /// Current mean (the search's best guess).
    pub fn mean(&self) -> &[f64] {
        &self.mean
    }

    /// Current step size σ.
    pub fn sigma(&self) -> f64 {
        self.sigma
    }

    /// Best candidate ever told and its fitness (`f = ∞` before the first `tell`).
    pub fn best(&self) -> (&[f64], f64) {
        (&self.best_x, self.best_f)
    }

    /// Completed generations (number of `tell`s).
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Fitness evaluations told so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Eigendecompositions done so far (full mode).
    pub fn eigen_count(&self) -> u64 {
        self.eigen_count
    }

    /// Square roots of C's eigenvalues (full) or of its diagonal (sep), as
    /// used for sampling.
    pub fn axis_lengths(&self) -> &[f64] {
        match &self.cov {
            Cov::Full { d, .. } | Cov::Sep { d, .. } => d,
        }
    }

    /// Samples λ candidates `x_k = m + σ B D z_k`. In full mode this first
    /// refreshes B, D if the lazy-update gap has passed. Calling `ask` again
    /// before `tell` discards the previous samples.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        let (n, lambda) = (self.params.n, self.params.lambda);
        if self.mode == CmaMode::Full
            && self.generation - self.eigen_generation >= self.params.eigen_gap
        {
            self.update_eigen();
        }
        // Draw z column by column (candidate k's n values in order) so the
        // random stream does not depend on anything but the seed.
        let mut z = vec![0.0; n * lambda];
        for v in z.iter_mut() {
            *v = StandardNormal.sample(&mut self.rng);
        }
        let mut y = vec![0.0; n * lambda];
        match &self.cov {
            Cov::Full { b, d, .. } => {
                // y = B·(D ∘ z) for all λ columns in one pass over B.
                let mut dz = z.clone();
                for col in dz.chunks_exact_mut(n) {
                    for (v, di) in col.iter_mut().zip(d) {
                        *v *= di;
                    }
                }
                mul_b(b, n, &dz, lambda, &mut y);
            }
            Cov::Sep { d, .. } => {
                for k in 0..lambda {
                    for i in 0..n {
                        y[k * n + i] = d[i] * z[k * n + i];
                    }
                }
            }
        }
        let pop = (0..lambda)
            .map(|k| {
                (0..n)
                    .map(|i| self.mean[i] + self.sigma * y[k * n + i])
                    .collect()
            })
            .collect();
        self.pending = Some(Pending { y, z });
        pop
    }

    /// Updates the distribution from the fitness (lower is better) of the
    /// candidates of the last [`CmaEs::ask`], in the same order. NaN counts as
    /// the worst value. The candidates themselves are reconstructed, so pass
    /// only the fitness.
    pub fn tell(&mut self, fitness: &[f64]) -> Result<(), CmaError> {
        let (n, lambda, mu) = (self.params.n, self.params.lambda, self.params.mu);
        if fitness.len() != lambda {
            return Err(CmaError::Invalid(format!(
                "tell: {} fitness values for a population of {lambda}",
                fitness.len()
            )));
        }
        let Some(pending) = self.pending.take() else {
            return Err(CmaError::Invalid("tell without a preceding ask".into()));
        };
        let key = |f: f64| if f.is_nan() { f64::INFINITY } else { f };
        let mut order: Vec<usize> = (0..lambda).collect();
        // Stable sort: ties keep the sampling order, so the result is deterministic.
        order.sort_by(|&a, &b| key(fitness[a]).total_cmp(&key(fitness[b])));

        let best = order[0];
        if key(fitness[best]) < self.best_f || self.evaluations == 0 {
            self.best_f = key(fitness[best]);
            for i in 0..n {
                self.best_x[i] = self.mean[i] + self.sigma * pending.y[best * n + i];
            }
        }
        self.evaluations += lambda as u64;

        let p = &self.params;
        let w = &p.weights;
        // y_w = Σ wᵢ y_{i:λ} and z_w = Σ wᵢ z_{i:λ} over the μ best.
        let mut yw = vec![0.0; n];
        let mut zw = vec![0.0; n];
        for (j, &k) in order[..mu].iter().enumerate() {
            for i in 0..n {
                yw[i] += w[j] * pending.y[k * n + i];
                zw[i] += w[j] * pending.z[k * n + i];
            }
        }
        // C^{-1/2} y_w = B D⁻¹ Bᵀ · B D z_w = B z_w, exact for the (possibly
        // stale) B, D the candidates were sampled with.
        let bzw = match &self.cov {
            Cov::Full { b, .. } => {
                let mut out = vec![0.0; n];
                mul_b(b, n, &zw, 1, &mut out);
                out
            }
            Cov::Sep { .. } => zw,
        };
        // Mean (c_m = 1).
        for i in 0..n {
            self.mean[i] += self.sigma * yw[i];
        }
        // Step-size path.
        let cs = p.c_sigma;
        let s = (cs * (2.0 - cs) * p.mueff).sqrt();
        for i in 0..n {
            self.ps[i] = (1.0 - cs) * self.ps[i] + s * bzw[i];
        }
        let ps_norm = self.ps.iter().map(|v| v * v).sum::<f64>().sqrt();
        let g1 = (self.generation + 1) as f64;
        let hsig = ps_norm / (1.0 - (1.0 - cs).powf(2.0 * g1)).sqrt() / p.chi_n
            < 1.4 + 2.0 / (n as f64 + 1.0);
        // Rank-one path, stalled while the step size is growing fast.
        let cc = p.c_c;
        let sc = if hsig {
            (cc * (2.0 - cc) * p.mueff).sqrt()
        } else {
            0.0
        };
        for i in 0..n {
            self.pc[i] = (1.0 - cc) * self.pc[i] + sc * yw[i];
        }
        let delta_h = if hsig { 0.0 } else { cc * (2.0 - cc) };
        // C ← a·C + c₁ p_c p_cᵀ + c_μ Σᵢ w°ᵢ y_{i:λ} y_{i:λ}ᵀ over all λ ranks,
        // with a = 1 + c₁δ(h_σ) − c₁ − c_μ Σ wⱼ, and for negative weights
        // w°ᵢ = wᵢ · n / ‖C^{-1/2} y_{i:λ}‖² (= wᵢ n / ‖z‖², B orthogonal), which bounds
        // how much the active update can shrink C.
        let a = 1.0 + p.c1 * delta_h - p.c1 - p.cmu * w.iter().sum::<f64>();
        let mut v = Vec::with_capacity(n * (lambda + 1));
        let mut coef = Vec::with_capacity(lambda + 1);
        v.extend_from_slice(&self.pc);
        coef.push(p.c1);
        for (j, &k) in order.iter().enumerate() {
            if w[j] == 0.0 {
                continue;
            }
            let col = &pending.y[k * n..(k + 1) * n];
            let wo = if w[j] > 0.0 {
                w[j]
            } else {
                let nz2: f64 = pending.z[k * n..(k + 1) * n].iter().map(|x| x * x).sum();
                w[j] * n as f64 / nz2.max(f64::MIN_POSITIVE)
            };
            v.extend_from_slice(col);
            coef.push(p.cmu * wo);
        }
        match &mut self.cov {
            Cov::Full { c, .. } => rank_update(c, n, a, &v, &coef),
            Cov::Sep { c, d } => {
                for i in 0..n {
                    let mut s = a * c[i];
                    for (col, &f) in v.chunks_exact(n).zip(&coef) {
                        s += f * (col[i] * col[i]);
                    }
                    c[i] = s;
                    d[i] = s.sqrt();
                }
            }
        }
        // CSA.
        self.sigma *= ((cs / p.d_sigma) * (ps_norm / p.chi_n - 1.0)).exp();
        self.generation += 1;
        Ok(())
    }

    /// Recomputes B and D from C (full mode): C = B diag(D²) Bᵀ. Crate-visible
    /// so that [`crate::bench`] can time it alone.
    pub(crate) fn update_eigen(&mut self) {
        let n = self.params.n;
        if let Cov::Full { c, b, d } = &mut self.cov {
            let mut eig = vec![0.0; n];
            symmetric_eigen(c, n, &mut eig, b);
            // Round-off can make tiny eigenvalues negative; keep C positive
            // definite by flooring them relative to the largest.
            let floor = eig.iter().cloned().fold(0.0f64, f64::max) * 1e-20;
            for (di, &e) in d.iter_mut().zip(&eig) {
                *di = e.max(floor).max(f64::MIN_POSITIVE).sqrt();
            }
        }
        self.eigen_generation = self.generation;
        self.eigen_count += 1;
    }

    /// Restarts the lazy-update gap as if B, D had just been recomputed, so
    /// the next `ask` does not decompose: lets [`crate::bench`] time ordinary
    /// generations without the eigendecomposition.
    pub(crate) fn postpone_eigen(&mut self) {
        self.eigen_generation = self.generation;
    }
}

/// out = B·x for `k` columns of x, B column-major n×n. Parallel over row
/// blocks; each output element sums over B's columns in ascending order, so
/// the result does not depend on the number of threads.
fn mul_b(b: &[f64], n: usize, x: &[f64], k: usize, out: &mut [f64]) {
    let n_blocks = n.div_ceil(ROW_BLOCK);
    let blocks: Vec<Vec<f64>> = (0..n_blocks)
        .into_par_iter()
        .map(|blk| {
            let r0 = blk * ROW_BLOCK;
            let r1 = (r0 + ROW_BLOCK).min(n);
            let h = r1 - r0;
            let mut acc = vec![0.0; h * k];
            for j in 0..n {
                let bcol = &b[j * n + r0..j * n + r1];
                for (col, dst) in acc.chunks_exact_mut(h).enumerate() {
                    let s = x[col * n + j];
                    for (o, bv) in dst.iter_mut().zip(bcol) {
                        *o += bv * s;
                    }
                }
            }
            acc
        })
        .collect();
    for (blk, acc) in blocks.iter().enumerate() {
        let r0 = blk * ROW_BLOCK;
        let h = acc.len() / k;
        for col in 0..k {
            out[col * n + r0..col * n + r0 + h].copy_from_slice(&acc[col * h..(col + 1) * h]);
        }
    }
}

/// C ← a·C + Σₜ coefₜ vₜ vₜᵀ on the lower triangle (i ≥ j) of the
/// column-major n×n C, with vₜ the columns of V (n × coef.len()). Only the
/// lower triangle is maintained: it is all the eigendecomposition reads, and
/// it halves the work. Parallel over C's columns; every element is computed
/// in the same order for any thread count.
fn rank_update(c: &mut [f64], n: usize, a: f64, v: &[f64], coef: &[f64]) {
    c.par_chunks_mut(n).enumerate().for_each(|(j, col)| {
        let lower = &mut col[j..];
        for cij in lower.iter_mut() {
            *cij *= a;
        }
        for (t, &f) in coef.iter().enumerate() {
            let vt = &v[t * n..(t + 1) * n];
            let s = f * vt[j];
            for (cij, vi) in lower.iter_mut().zip(&vt[j..]) {
                *cij += s * vi;
            }
        }
    });
}

/// Eigendecomposition of the symmetric n×n column-major `c` (lower triangle
/// read) with faer, single-threaded so that the result is reproducible:
/// eigenvalues into `eig`, eigenvectors (columns) into `u`.
fn symmetric_eigen(c: &[f64], n: usize, eig: &mut [f64], u: &mut [f64]) {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd;
    let a = faer::MatRef::from_column_major_slice(c, n, n);
    let um = faer::MatMut::from_column_major_slice_mut(u, n, n);
    let s = faer::diag::DiagMut::from_slice_mut(eig);
    let par = faer::Par::Seq;
    let mut buf = MemBuffer::new(evd::self_adjoint_evd_scratch::<f64>(
        n,
        evd::ComputeEigenvectors::Yes,
        par,
        Default::default(),
    ));
    let res = evd::self_adjoint_evd(
        a,
        s,
        Some(um),
        par,
        MemStack::new(&mut buf),
        Default::default(),
    );
    if res.is_err() {
        // The QR iteration did not converge (only for pathological C, e.g.
        // with NaNs): fall back to the diagonal so the search can go on.
        u.fill(0.0);
        for i in 0..n {
            u[i * n + i] = 1.0;
            eig[i] = c[i * n + i].abs();
        }
    }
}

impl crate::strategy::AskTell for CmaEs {
    type Error = CmaError;

    fn dim(&self) -> usize {
        self.params.n
    }

    fn popsize(&self) -> usize {
        self.params.lambda
    }

    fn ask(&mut self) -> Vec<Vec<f64>> {
        CmaEs::ask(self)
    }

    fn tell(&mut self, fitness: &[f64]) -> Result<(), CmaError> {
        CmaEs::tell(self, fitness)
    }

    fn mean(&self) -> &[f64] {
        &self.mean
    }

    fn generation(&self) -> u64 {
        self.generation
    }

    fn step_size(&self) -> f64 {
        self.sigma
    }

    fn mirrored(&self) -> bool {
        false
    }
}
