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

// Index loops mirror the tutorial's per-coordinate formulas.
#![allow(clippy::needless_range_loop)]

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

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
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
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

    /// Recomputes B and D from C (full mode): C = B diag(D²) Bᵀ.
    fn update_eigen(&mut self) {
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

// ---------------------------------------------------------------------------
// Checkpoints: one file = a JSON header line + raw little-endian f64 arrays.
// ---------------------------------------------------------------------------

const CHECKPOINT_FORMAT: &str = "forage-cmaes-checkpoint";
/// 1: C and B in full, inline. 2: only C's lower triangle (the part that is
/// maintained; the upper one stays zero), and B optionally in a basis file of
/// its own, which checkpoints share until the next eigendecomposition. At
/// n = 4,803 a checkpoint is then 92 MB instead of 369 MB.
const CHECKPOINT_VERSION: u32 = 2;
const BASIS_FORMAT: &str = "forage-cmaes-basis";

/// The checkpoint's first line.
#[derive(Serialize, Deserialize, Debug, PartialEq)]
struct Header {
    format: String,
    version: u32,
    mode: CmaMode,
    n: usize,
    lambda: usize,
    seed: u64,
    generation: u64,
    evaluations: u64,
    eigen_generation: u64,
    eigen_count: u64,
    /// σ and best f as raw bits so that they round-trip exactly (f may be ∞).
    sigma_bits: u64,
    best_f_bits: u64,
    /// ChaCha state: key (hex), stream, word position (decimal string, u128).
    rng_seed: String,
    rng_stream: u64,
    rng_word_pos: String,
    /// Names and lengths of the f64 arrays that follow, in order.
    arrays: Vec<(String, usize)>,
    /// Where B is, when not among the arrays: a file in the same folder.
    #[serde(default)]
    basis: Option<BasisRef>,
}

/// A checkpoint's reference to its basis file.
#[derive(Serialize, Deserialize, Debug, PartialEq, Clone)]
struct BasisRef {
    /// File name, in the checkpoint's folder.
    file: String,
    /// [`checksum`] of B, so a stale or foreign basis file is detected.
    checksum: String,
}

/// A basis file's first line.
#[derive(Serialize, Deserialize, Debug, PartialEq)]
struct BasisHeader {
    format: String,
    n: usize,
    checksum: String,
}

/// FNV-1a over the values' bits: cheap next to writing them.
fn checksum(v: &[f64]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for x in v {
        h ^= x.to_bits();
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// An array as stored: whole, or the lower triangle (i ≥ j) of a column-major
/// n×n matrix, column by column.
enum Stored<'a> {
    Whole(&'a [f64]),
    Lower(&'a [f64], usize),
}

impl Stored<'_> {
    fn len(&self) -> usize {
        match self {
            Stored::Whole(v) => v.len(),
            Stored::Lower(_, n) => n * (n + 1) / 2,
        }
    }

    fn for_each_chunk(
        &self,
        f: &mut dyn FnMut(&[f64]) -> std::io::Result<()>,
    ) -> std::io::Result<()> {
        match self {
            Stored::Whole(v) => v.chunks(8192).try_for_each(f),
            Stored::Lower(c, n) => (0..*n).try_for_each(|j| f(&c[j * n + j..(j + 1) * n])),
        }
    }
}

/// Write a header line and arrays to `path` atomically (a temp file in the
/// same folder, synced, then renamed).
fn write_arrays_atomic(path: &Path, header: &str, arrays: &[Stored]) -> Result<(), CmaError> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let write = || -> std::io::Result<()> {
        let f = std::fs::File::create(&tmp)?;
        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
        w.write_all(header.as_bytes())?;
        w.write_all(b"\n")?;
        let mut buf = Vec::with_capacity(1 << 16);
        for a in arrays {
            a.for_each_chunk(&mut |chunk| {
                buf.clear();
                for x in chunk {
                    buf.extend_from_slice(&x.to_le_bytes());
                }
                w.write_all(&buf)
            })?;
        }
        let f = w.into_inner().map_err(|e| e.into_error())?;
        f.sync_all()?;
        drop(f);
        std::fs::rename(&tmp, path)
    };
    write().map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        CmaError::Io {
            path: path.to_path_buf(),
            source,
        }
    })
}

/// A checkpoint or basis file being read: its header line, then f64 arrays.
struct Reader {
    path: PathBuf,
    r: std::io::BufReader<std::fs::File>,
}

impl Reader {
    fn open(path: &Path) -> Result<(Reader, Vec<u8>), CmaError> {
        let f = std::fs::File::open(path).map_err(|source| CmaError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut rd = Reader {
            path: path.to_path_buf(),
            r: std::io::BufReader::with_capacity(1 << 20, f),
        };
        let mut line = Vec::new();
        loop {
            let mut byte = [0u8; 1];
            match rd.r.read(&mut byte) {
                Ok(0) => return Err(rd.bad("no header line".into())),
                Ok(_) if byte[0] == b'\n' => break,
                Ok(_) => line.push(byte[0]),
                Err(source) => {
                    return Err(CmaError::Io {
                        path: path.to_path_buf(),
                        source,
                    })
                }
            }
            if line.len() > 1 << 20 {
                return Err(rd.bad("header line longer than 1 MiB".into()));
            }
        }
        Ok((rd, line))
    }

    fn bad(&self, message: String) -> CmaError {
        CmaError::Checkpoint {
            path: self.path.clone(),
            message,
        }
    }

    /// Fill `dst` from the file; NaN is refused.
    fn read_into(&mut self, name: &str, dst: &mut [f64]) -> Result<(), CmaError> {
        let mut buf = vec![0u8; 8 * 8192];
        for chunk in dst.chunks_mut(8192) {
            let bytes = &mut buf[..8 * chunk.len()];
            self.r
                .read_exact(bytes)
                .map_err(|e| self.bad(format!("array {name}: {e} (file truncated?)")))?;
            for (x, b) in chunk.iter_mut().zip(bytes.chunks_exact(8)) {
                *x = f64::from_le_bytes(b.try_into().expect("8 bytes"));
            }
        }
        if let Some(i) = dst.iter().position(|x| x.is_nan()) {
            return Err(self.bad(format!("array {name}[{i}] is NaN")));
        }
        Ok(())
    }

    fn expect_end(&mut self) -> Result<(), CmaError> {
        let mut rest = [0u8; 1];
        if self
            .r
            .read(&mut rest)
            .map_err(|e| self.bad(e.to_string()))?
            != 0
        {
            return Err(self.bad("trailing bytes after the arrays".into()));
        }
        Ok(())
    }
}

impl CmaEs {
    /// The arrays of a checkpoint of `version`, B among them if `inline_basis`.
    fn stored(&self, version: u32, inline_basis: bool) -> Vec<(&'static str, Stored<'_>)> {
        let mut a = vec![
            ("mean", Stored::Whole(&self.mean)),
            ("ps", Stored::Whole(&self.ps)),
            ("pc", Stored::Whole(&self.pc)),
            ("best_x", Stored::Whole(&self.best_x)),
        ];
        match &self.cov {
            Cov::Full { c, b, d } => {
                if version == 1 {
                    a.push(("C", Stored::Whole(c)));
                } else {
                    a.push(("C_lower", Stored::Lower(c, self.params.n)));
                }
                if inline_basis {
                    a.push(("B", Stored::Whole(b)));
                }
                a.push(("D", Stored::Whole(d)));
            }
            Cov::Sep { c, d } => {
                a.push(("C_diag", Stored::Whole(c)));
                a.push(("D", Stored::Whole(d)));
            }
        }
        a
    }

    /// Writes the full state atomically (temp file in the same directory,
    /// then rename). Only between generations: after `tell`, before `ask`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), CmaError> {
        self.save_with_basis(path, None::<&Path>)
    }

    /// Like [`CmaEs::save`], but with full covariance the eigenbasis B goes to
    /// `basis` (a file in the same folder), which is only rewritten when B has
    /// changed since it was written: B changes only at an eigendecomposition,
    /// so consecutive checkpoints share one basis file. Delete a basis file
    /// only once no kept checkpoint names it.
    pub fn save_with_basis(
        &self,
        path: impl AsRef<Path>,
        basis: Option<impl AsRef<Path>>,
    ) -> Result<(), CmaError> {
        let path = path.as_ref();
        if self.pending.is_some() {
            return Err(CmaError::Invalid(
                "save between ask and tell: checkpoint after tell".into(),
            ));
        }
        let basis_ref = match (&self.cov, basis) {
            (Cov::Full { b, .. }, Some(bp)) => Some(self.write_basis(path, bp.as_ref(), b)?),
            _ => None,
        };
        let arrays = self.stored(CHECKPOINT_VERSION, basis_ref.is_none());
        let header = Header {
            format: CHECKPOINT_FORMAT.into(),
            version: CHECKPOINT_VERSION,
            mode: self.mode,
            n: self.params.n,
            lambda: self.params.lambda,
            seed: self.seed,
            generation: self.generation,
            evaluations: self.evaluations,
            eigen_generation: self.eigen_generation,
            eigen_count: self.eigen_count,
            sigma_bits: self.sigma.to_bits(),
            best_f_bits: self.best_f.to_bits(),
            rng_seed: self
                .rng
                .get_seed()
                .iter()
                .map(|b| format!("{b:02x}"))
                .collect(),
            rng_stream: self.rng.get_stream(),
            rng_word_pos: self.rng.get_word_pos().to_string(),
            arrays: arrays
                .iter()
                .map(|(k, v)| (k.to_string(), v.len()))
                .collect(),
            basis: basis_ref,
        };
        let h = serde_json::to_string(&header).map_err(|e| CmaError::Invalid(e.to_string()))?;
        let data: Vec<Stored> = arrays.into_iter().map(|(_, v)| v).collect();
        write_arrays_atomic(path, &h, &data)
    }

    /// Make `bp` hold B (unless it already does) and return the reference to it.
    fn write_basis(&self, path: &Path, bp: &Path, b: &[f64]) -> Result<BasisRef, CmaError> {
        let folder = |p: &Path| p.parent().map(Path::to_path_buf).unwrap_or_default();
        let file = bp.file_name().map(|s| s.to_string_lossy().into_owned());
        let file = match file {
            Some(f) if folder(bp) == folder(path) => f,
            _ => {
                return Err(CmaError::Invalid(format!(
                    "basis file {} must be in the checkpoint's folder",
                    bp.display()
                )))
            }
        };
        let sum = checksum(b);
        let header = serde_json::to_string(&BasisHeader {
            format: BASIS_FORMAT.into(),
            n: self.params.n,
            checksum: sum.clone(),
        })
        .map_err(|e| CmaError::Invalid(e.to_string()))?;
        // Already there if its header line is ours and its length is right
        // (loading checks the data against the checksum).
        let expected_len = (header.len() + 1 + 8 * b.len()) as u64;
        let current = Reader::open(bp).is_ok_and(|(_, line)| line == header.as_bytes())
            && std::fs::metadata(bp).is_ok_and(|m| m.len() == expected_len);
        if !current {
            write_arrays_atomic(bp, &header, &[Stored::Whole(b)])?;
        }
        Ok(BasisRef {
            file,
            checksum: sum,
        })
    }

    /// Reads a checkpoint written by [`CmaEs::save`] or
    /// [`CmaEs::save_with_basis`] (version 1 or 2); continuing from it gives
    /// bit-identical results to a run that never stopped.
    pub fn load(path: impl AsRef<Path>) -> Result<CmaEs, CmaError> {
        let path = path.as_ref();
        let (mut rd, line) = Reader::open(path)?;
        let h: Header =
            serde_json::from_slice(&line).map_err(|e| rd.bad(format!("header: {e}")))?;
        if h.format != CHECKPOINT_FORMAT {
            return Err(rd.bad(format!(
                "format {:?}, expected {CHECKPOINT_FORMAT:?}",
                h.format
            )));
        }
        if h.version != 1 && h.version != CHECKPOINT_VERSION {
            return Err(rd.bad(format!(
                "version {}, this build reads 1 and {CHECKPOINT_VERSION}",
                h.version
            )));
        }
        if h.version == 1 && h.basis.is_some() {
            return Err(rd.bad("a version-1 checkpoint has no basis file".into()));
        }
        let (n, lambda) = (h.n, h.lambda);
        if n == 0 || lambda < 2 {
            return Err(rd.bad(format!("n = {n}, lambda = {lambda}")));
        }
        let mut s = CmaEs::new(
            vec![0.0; n],
            1.0,
            CmaOptions {
                popsize: Some(lambda),
                mode: h.mode,
                seed: h.seed,
            },
        )
        .map_err(|e| rd.bad(e.to_string()))?;
        if h.basis.is_some() && h.mode != CmaMode::Full {
            return Err(rd.bad("a basis file, but the mode is not full".into()));
        }
        let expected: Vec<(String, usize)> = s
            .stored(h.version, h.basis.is_none())
            .iter()
            .map(|(k, v)| (k.to_string(), v.len()))
            .collect();
        if h.arrays != expected {
            return Err(rd.bad(format!(
                "arrays {:?} do not match n = {n}, mode {:?} (expected {:?})",
                h.arrays, h.mode, expected
            )));
        }
        rd.read_into("mean", &mut s.mean)?;
        rd.read_into("ps", &mut s.ps)?;
        rd.read_into("pc", &mut s.pc)?;
        rd.read_into("best_x", &mut s.best_x)?;
        match &mut s.cov {
            Cov::Full { c, b, d } => {
                if h.version == 1 {
                    rd.read_into("C", c)?;
                } else {
                    // The upper triangle stays as `new` left it: zero, as in
                    // a run that never stopped.
                    for j in 0..n {
                        rd.read_into("C_lower", &mut c[j * n + j..(j + 1) * n])?;
                    }
                }
                match &h.basis {
                    None => rd.read_into("B", b)?,
                    Some(r) => read_basis(path, r, n, b)?,
                }
                rd.read_into("D", d)?;
            }
            Cov::Sep { c, d } => {
                rd.read_into("C_diag", c)?;
                rd.read_into("D", d)?;
            }
        }
        rd.expect_end()?;
        let bad = |m: String| rd.bad(m);
        let seed_bytes: Vec<u8> = (0..h.rng_seed.len() / 2)
            .map(|i| u8::from_str_radix(&h.rng_seed[2 * i..2 * i + 2], 16))
            .collect::<Result<_, _>>()
            .map_err(|e| bad(format!("rng_seed: {e}")))?;
        let key: [u8; 32] = seed_bytes
            .try_into()
            .map_err(|_| bad("rng_seed: expected 64 hex digits".into()))?;
        let word_pos: u128 = h
            .rng_word_pos
            .parse()
            .map_err(|e| bad(format!("rng_word_pos: {e}")))?;
        let mut rng = ChaCha8Rng::from_seed(key);
        rng.set_stream(h.rng_stream);
        rng.set_word_pos(word_pos);
        s.rng = rng;
        s.sigma = f64::from_bits(h.sigma_bits);
        if !(s.sigma.is_finite() && s.sigma > 0.0) {
            return Err(bad(format!("sigma = {}", s.sigma)));
        }
        s.best_f = f64::from_bits(h.best_f_bits);
        s.generation = h.generation;
        s.evaluations = h.evaluations;
        s.eigen_generation = h.eigen_generation;
        s.eigen_count = h.eigen_count;
        if s.eigen_generation > s.generation {
            return Err(bad("eigen_generation is after generation".into()));
        }
        Ok(s)
    }
}

/// Read the basis file a checkpoint names into `b`, checking it is that one.
fn read_basis(ckpt: &Path, r: &BasisRef, n: usize, b: &mut [f64]) -> Result<(), CmaError> {
    let bp = ckpt.parent().unwrap_or(Path::new("")).join(&r.file);
    let (mut rd, line) = Reader::open(&bp)?;
    let h: BasisHeader =
        serde_json::from_slice(&line).map_err(|e| rd.bad(format!("basis header: {e}")))?;
    if h.format != BASIS_FORMAT || h.n != n {
        return Err(rd.bad(format!(
            "format {:?}, n = {}: expected {BASIS_FORMAT:?}, n = {n}",
            h.format, h.n
        )));
    }
    if h.checksum != r.checksum {
        return Err(rd.bad(format!(
            "basis checksum {}, but {} expects {}",
            h.checksum,
            ckpt.display(),
            r.checksum
        )));
    }
    rd.read_into("B", b)?;
    rd.expect_end()?;
    if checksum(b) != r.checksum {
        return Err(rd.bad("the basis data do not match its checksum (corrupt file)".into()));
    }
    Ok(())
}

/// Timings of [`bench_generation`].
#[derive(Clone, Debug, Serialize)]
pub struct GenerationBench {
    /// Dimension.
    pub n: usize,
    /// Population size.
    pub lambda: usize,
    /// Covariance model.
    pub mode: CmaMode,
    /// Mean seconds of an ordinary generation (ask + tell, no eigendecomposition).
    pub generation_s: f64,
    /// Seconds of one eigendecomposition (full mode; 0 for sep).
    pub eigen_s: f64,
    /// Generations between eigendecompositions.
    pub eigen_gap: u64,
    /// Amortised seconds per generation including the eigendecompositions.
    pub amortised_s: f64,
}

/// Measures CMA-ES generation times at dimension `n` with population
/// `lambda` on a cheap fitness (sphere), for `generations` ordinary
/// generations; with `with_eigen` also one eigendecomposition.
pub fn bench_generation(
    n: usize,
    lambda: usize,
    mode: CmaMode,
    generations: usize,
    with_eigen: bool,
) -> GenerationBench {
    let mut es = CmaEs::new(
        vec![0.0; n],
        0.1,
        CmaOptions {
            popsize: Some(lambda),
            mode,
            seed: 1,
        },
    )
    .expect("valid benchmark parameters");
    let gens = generations.max(1);
    let t = Instant::now();
    for _ in 0..gens {
        // Keep the lazy eigendecomposition out of the ordinary timing.
        es.eigen_generation = es.generation;
        let pop = es.ask();
        let f: Vec<f64> = pop.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
        es.tell(&f).expect("population size matches");
    }
    let generation_s = t.elapsed().as_secs_f64() / gens as f64;
    let eigen_s = if with_eigen && mode == CmaMode::Full {
        let t = Instant::now();
        es.update_eigen();
        t.elapsed().as_secs_f64()
    } else {
        0.0
    };
    let gap = es.params.eigen_gap;
    GenerationBench {
        n,
        lambda,
        mode,
        generation_s,
        eigen_s,
        eigen_gap: gap,
        amortised_s: generation_s + eigen_s / gap as f64,
    }
}

/// Timings of [`bench_checkpoint`] (seconds, bytes).
#[derive(Clone, Debug, Serialize)]
pub struct CheckpointBench {
    /// [`CmaEs::save`]: everything in one file (C's lower triangle and B).
    pub inline_s: f64,
    /// [`CmaEs::save_with_basis`] when the basis file must be (re)written.
    pub new_basis_s: f64,
    /// [`CmaEs::save_with_basis`] when the basis file is current: an
    /// ordinary training generation.
    pub shared_basis_s: f64,
    /// Size of the inline checkpoint.
    pub inline_bytes: u64,
    /// Size of a checkpoint whose basis is in its own file.
    pub shared_bytes: u64,
}

/// Measures writing a full-covariance checkpoint at dimension `n` (files in
/// `dir`, removed afterwards).
pub fn bench_checkpoint(n: usize, dir: &Path) -> Result<CheckpointBench, CmaError> {
    let es = CmaEs::new(vec![0.0; n], 0.1, CmaOptions::default())?;
    let io = |source| CmaError::Io {
        path: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(io)?;
    let (inline, ck, basis) = (
        dir.join("inline.cma"),
        dir.join("ck.cma"),
        dir.join("basis.cma"),
    );
    let timed = |f: &dyn Fn() -> Result<(), CmaError>| -> Result<f64, CmaError> {
        let t = Instant::now();
        f()?;
        Ok(t.elapsed().as_secs_f64())
    };
    let inline_s = timed(&|| es.save(&inline))?;
    let _ = std::fs::remove_file(&basis);
    let new_basis_s = timed(&|| es.save_with_basis(&ck, Some(&basis)))?;
    let shared_basis_s = timed(&|| es.save_with_basis(&ck, Some(&basis)))?;
    let size = |p: &Path| std::fs::metadata(p).map(|m| m.len()).map_err(io);
    let out = CheckpointBench {
        inline_s,
        new_basis_s,
        shared_basis_s,
        inline_bytes: size(&inline)?,
        shared_bytes: size(&ck)?,
    };
    for p in [&inline, &ck, &basis] {
        let _ = std::fs::remove_file(p);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sphere(x: &[f64]) -> f64 {
        x.iter().map(|v| v * v).sum()
    }

    fn rosenbrock(x: &[f64]) -> f64 {
        x.windows(2)
            .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
            .sum()
    }

    /// Evaluations until f < 1e-8 (or `None` after `max_evals`).
    fn evals_to_target(
        f: fn(&[f64]) -> f64,
        n: usize,
        mode: CmaMode,
        seed: u64,
        max_evals: u64,
    ) -> Option<u64> {
        let mut es = CmaEs::new(
            vec![0.5; n],
            0.5,
            CmaOptions {
                popsize: None,
                mode,
                seed,
            },
        )
        .unwrap();
        while es.evaluations() < max_evals {
            let pop = es.ask();
            let fit: Vec<f64> = pop.iter().map(|x| f(x)).collect();
            es.tell(&fit).unwrap();
            if es.best().1 < 1e-8 {
                return Some(es.evaluations());
            }
        }
        None
    }

    fn median_evals(
        f: fn(&[f64]) -> f64,
        n: usize,
        mode: CmaMode,
        seeds: u64,
        max_evals: u64,
    ) -> u64 {
        let mut v: Vec<u64> = (0..seeds)
            .map(|s| evals_to_target(f, n, mode, s, max_evals).unwrap_or(u64::MAX))
            .collect();
        v.sort();
        v[v.len() / 2]
    }

    /// Median within 1.5× of pycma's (measured here), and not suspiciously
    /// better either (that would mean the test function is wrong).
    fn assert_close_to_pycma(got: u64, pycma: f64, what: &str) {
        let r = got as f64 / pycma;
        eprintln!("{what}: median {got} evaluations (pycma ≈ {pycma}, ratio {r:.2})");
        assert!(
            (1.0 / 1.5..=1.5).contains(&r),
            "{what}: median {got} evaluations, pycma ≈ {pycma} (ratio {r:.2})"
        );
    }

    #[test]
    fn default_parameters_match_the_tutorial() {
        let p = StrategyParams::new(10, 10, CmaMode::Full);
        assert_eq!(p.mu, 5);
        assert_eq!(p.weights.len(), 10);
        assert!((p.weights[..5].iter().sum::<f64>() - 1.0).abs() < 1e-15);
        assert!(p.weights.windows(2).all(|w| w[0] > w[1]));
        assert!(p.weights[4] > 0.0 && p.weights[5] < 0.0);
        // Hand-computed for n = 10, λ = 10: w' = ln 5.5 − ln i.
        let raw: Vec<f64> = (1..=5).map(|i| 5.5f64.ln() - (i as f64).ln()).collect();
        let s: f64 = raw.iter().sum();
        let mueff = s * s / raw.iter().map(|w| w * w).sum::<f64>();
        assert!((p.mueff - mueff).abs() < 1e-12);
        assert!((p.mueff - 3.1672).abs() < 1e-3);
        assert!((p.c_sigma - (mueff + 2.0) / (mueff + 15.0)).abs() < 1e-15);
        assert!((p.c1 - 2.0 / (11.3f64.powi(2) + mueff)).abs() < 1e-15);
        let cmu = 2.0 * (mueff - 2.0 + 1.0 / mueff) / (144.0 + mueff);
        assert!((p.cmu - cmu).abs() < 1e-15);
        // Negative weights: raw ln 5.5 − ln i for i = 6..10, scaled to sum to
        // −min(1 + c₁/c_μ, 1 + 2μ⁻_eff/(μ_eff + 2), (1 − c₁ − c_μ)/(n c_μ)).
        let neg: Vec<f64> = (6..=10).map(|i| 5.5f64.ln() - (i as f64).ln()).collect();
        let ns: f64 = neg.iter().sum();
        let mueff_neg = ns * ns / neg.iter().map(|w| w * w).sum::<f64>();
        let alpha = (1.0 + p.c1 / cmu)
            .min(1.0 + 2.0 * mueff_neg / (mueff + 2.0))
            .min((1.0 - p.c1 - cmu) / (10.0 * cmu));
        assert!((p.weights[5..].iter().sum::<f64>() + alpha).abs() < 1e-12);
        assert!((p.weights[9] - alpha * neg[4] / -ns).abs() < 1e-15);
        assert_eq!(
            CmaEs::new(vec![0.0; 10], 1.0, CmaOptions::default())
                .unwrap()
                .popsize(),
            10
        );
        assert_eq!(
            CmaEs::new(
                vec![0.0; 4803],
                1.0,
                CmaOptions {
                    mode: CmaMode::Sep,
                    ..Default::default()
                }
            )
            .unwrap()
            .popsize(),
            4 + 25
        );
        // n = 4803, λ = 8: the lazy gap is a hundred-odd generations.
        let p = StrategyParams::new(4803, 8, CmaMode::Full);
        assert!((50..400).contains(&p.eigen_gap), "gap {}", p.eigen_gap);
        let s = StrategyParams::new(4803, 8, CmaMode::Sep);
        assert!((s.c1 / p.c1 - 4805.0 / 3.0).abs() < 1e-6);
    }

    #[test]
    fn sphere_10_and_30_like_pycma() {
        assert_close_to_pycma(
            median_evals(sphere, 10, CmaMode::Full, 5, 20_000),
            1300.0,
            "Sphere-10",
        );
        assert_close_to_pycma(
            median_evals(sphere, 30, CmaMode::Full, 3, 50_000),
            3500.0,
            "Sphere-30",
        );
    }

    #[test]
    fn rosenbrock_10_like_pycma() {
        assert_close_to_pycma(
            median_evals(rosenbrock, 10, CmaMode::Full, 5, 40_000),
            4300.0,
            "Rosenbrock-10",
        );
    }

    #[test]
    fn rosenbrock_30_like_pycma() {
        assert_close_to_pycma(
            median_evals(rosenbrock, 30, CmaMode::Full, 3, 200_000),
            35_000.0,
            "Rosenbrock-30",
        );
    }

    #[test]
    fn sep_solves_sphere_30() {
        let e = median_evals(sphere, 30, CmaMode::Sep, 3, 50_000);
        assert!(e < 50_000, "sep-CMA-ES did not reach 1e-8 on Sphere-30");
    }

    #[test]
    fn same_seed_same_run_other_seed_other_run() {
        let run = |seed| {
            let mut es = CmaEs::new(
                vec![0.5; 8],
                0.5,
                CmaOptions {
                    seed,
                    ..Default::default()
                },
            )
            .unwrap();
            for _ in 0..20 {
                let pop = es.ask();
                let f: Vec<f64> = pop.iter().map(|x| rosenbrock(x)).collect();
                es.tell(&f).unwrap();
            }
            es.mean().to_vec()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }

    fn drive(es: &mut CmaEs, gens: usize) -> Vec<Vec<f64>> {
        let mut all = Vec::new();
        for _ in 0..gens {
            let pop = es.ask();
            let f: Vec<f64> = pop.iter().map(|x| rosenbrock(x)).collect();
            es.tell(&f).unwrap();
            all.extend(pop);
        }
        all
    }

    fn checkpoint_resume_identical(mode: CmaMode) {
        let dir =
            std::env::temp_dir().join(format!("forage-cma-test-{}-{mode:?}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cma.ckpt");
        let opts = CmaOptions {
            popsize: Some(8),
            mode,
            seed: 11,
        };
        // Small n has an eigen gap of 1; at n = 200, λ = 8 it is 5, so the
        // stale B, D and the gap counter must survive the checkpoint.
        let n = 200;
        let mut a = CmaEs::new(vec![0.5; n], 0.3, opts.clone()).unwrap();
        let mut b = CmaEs::new(vec![0.5; n], 0.3, opts).unwrap();
        drive(&mut a, 7);
        drive(&mut b, 7);
        b.save(&path).unwrap();
        let mut c = CmaEs::load(&path).unwrap();
        let pa = drive(&mut a, 9);
        let pc = drive(&mut c, 9);
        assert!(pa == pc, "resumed run sampled different candidates");
        assert_eq!(a.mean(), c.mean());
        assert_eq!(a.sigma().to_bits(), c.sigma().to_bits());
        assert_eq!(a.best().1.to_bits(), c.best().1.to_bits());
        assert_eq!(a.generation(), c.generation());
        assert_eq!(a.eigen_count(), c.eigen_count());
        // No temp file left behind.
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // The same through a basis file, and through the version-1 layout.
        let basis = dir.join("basis.cma");
        let mut b2 = b.clone();
        b2.save_with_basis(&path, Some(&basis)).unwrap();
        assert_eq!(basis.exists(), mode == CmaMode::Full);
        let mut c2 = CmaEs::load(&path).unwrap();
        assert!(drive(&mut b2, 9) == drive(&mut c2, 9));
        let v1 = dir.join("v1.cma");
        save_v1(&b, &v1);
        let mut c1 = CmaEs::load(&v1).unwrap();
        assert!(
            drive(&mut c1, 9) == pa,
            "a version-1 checkpoint resumed differently"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// A checkpoint in the version-1 layout (C and B whole, inline).
    fn save_v1(es: &CmaEs, path: &Path) {
        es.save(path).unwrap();
        let bytes = std::fs::read(path).unwrap();
        let end = bytes.iter().position(|&b| b == b'\n').unwrap();
        let mut h: Header = serde_json::from_slice(&bytes[..end]).unwrap();
        h.version = 1;
        let stored = es.stored(1, true);
        h.arrays = stored
            .iter()
            .map(|(k, v)| (k.to_string(), v.len()))
            .collect();
        let data: Vec<Stored> = stored.into_iter().map(|(_, v)| v).collect();
        write_arrays_atomic(path, &serde_json::to_string(&h).unwrap(), &data).unwrap();
    }

    #[test]
    fn checkpoints_share_a_basis_file_until_it_changes() {
        let dir = std::env::temp_dir().join(format!("forage-cma-basis-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (ck, basis) = (dir.join("ck.cma"), dir.join("basis.cma"));
        let opts = CmaOptions {
            popsize: Some(8),
            mode: CmaMode::Full,
            seed: 3,
        };
        // n = 200, λ = 8: an eigendecomposition every 5 generations.
        let mut es = CmaEs::new(vec![0.5; 200], 0.3, opts).unwrap();
        let sum_of = |p: &Path| {
            let (_, line) = Reader::open(p).unwrap();
            serde_json::from_slice::<BasisHeader>(&line)
                .unwrap()
                .checksum
        };
        let mut writes = 0;
        let mut last: Option<(String, u64)> = None;
        for _ in 0..12 {
            drive(&mut es, 1);
            let before = std::fs::metadata(&basis)
                .ok()
                .map(|m| m.modified().unwrap());
            es.save_with_basis(&ck, Some(&basis)).unwrap();
            let after = std::fs::metadata(&basis).unwrap().modified().unwrap();
            let now = (sum_of(&basis), es.eigen_count());
            if let Some((sum, count)) = &last {
                // Same eigenbasis ⇔ same checksum; the file is rewritten only
                // when the basis changed.
                assert_eq!(*count == now.1, *sum == now.0);
                if *count == now.1 {
                    assert_eq!(before, Some(after), "unchanged basis was rewritten");
                }
            }
            if last.as_ref().is_none_or(|(_, c)| *c != now.1) {
                writes += 1;
            }
            last = Some(now);
        }
        assert!(
            writes >= 3,
            "expected several eigendecompositions, saw {writes}"
        );
        // The checkpoint is smaller than C and B whole: C's lower triangle only.
        let n = 200u64;
        let len = std::fs::metadata(&ck).unwrap().len();
        assert!(len < 8 * (n * (n + 1) / 2 + 6 * n) + 4096, "{len} bytes");
        // A stale or damaged basis is a clear error.
        let good = std::fs::read(&basis).unwrap();
        let mut other = CmaEs::new(vec![0.1; 200], 0.3, CmaOptions::default()).unwrap();
        drive(&mut other, 6);
        other
            .save_with_basis(dir.join("x.cma"), Some(&basis))
            .unwrap();
        let e = CmaEs::load(&ck).unwrap_err().to_string();
        assert!(e.contains("basis.cma") && e.contains("checksum"), "{e}");
        let mut bad = good.clone();
        let k = bad.len() - 4;
        bad[k] ^= 0x10;
        std::fs::write(&basis, &bad).unwrap();
        let e = CmaEs::load(&ck).unwrap_err().to_string();
        assert!(e.contains("checksum") || e.contains("NaN"), "{e}");
        std::fs::remove_file(&basis).unwrap();
        let e = CmaEs::load(&ck).unwrap_err().to_string();
        assert!(e.contains("basis.cma"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn checkpoint_resume_gives_identical_results_full() {
        checkpoint_resume_identical(CmaMode::Full);
    }

    #[test]
    fn checkpoint_resume_gives_identical_results_sep() {
        checkpoint_resume_identical(CmaMode::Sep);
    }

    #[test]
    fn bad_checkpoints_are_clear_errors() {
        let dir = std::env::temp_dir().join(format!("forage-cma-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("cma.ckpt");
        let mut es = CmaEs::new(vec![0.5; 5], 0.3, CmaOptions::default()).unwrap();
        drive(&mut es, 2);
        es.save(&path).unwrap();
        let good = std::fs::read(&path).unwrap();
        let err_of = |bytes: &[u8]| {
            std::fs::write(&path, bytes).unwrap();
            CmaEs::load(&path).unwrap_err().to_string()
        };
        let e = err_of(&good[..good.len() - 3]);
        assert!(e.contains("cma.ckpt") && e.contains("truncated"), "{e}");
        let mut longer = good.clone();
        longer.extend_from_slice(&[0; 8]);
        assert!(err_of(&longer).contains("trailing"));
        let text = String::from_utf8_lossy(&good).into_owned();
        let hdr_end = good.iter().position(|&b| b == b'\n').unwrap();
        let hdr = &text[..hdr_end];
        let swap = |from: &str, to: &str| {
            let mut v = hdr.replace(from, to).into_bytes();
            v.extend_from_slice(&good[hdr_end..]);
            v
        };
        assert!(err_of(&swap("\"version\":2", "\"version\":7")).contains("version 7"));
        assert!(err_of(&swap("\"n\":5", "\"n\":6")).contains("do not match"));
        assert!(err_of(b"garbage").contains("no header"));
        let e = CmaEs::load(dir.join("missing")).unwrap_err().to_string();
        assert!(e.contains("missing"), "{e}");
        // Save mid-generation is refused; tell needs ask and the right length.
        let _ = es.ask();
        assert!(es.save(&path).is_err());
        assert!(es.tell(&[1.0]).is_err());
        let mut fresh = CmaEs::new(vec![0.5; 5], 0.3, CmaOptions::default()).unwrap();
        assert!(fresh.tell(&vec![0.0; fresh.popsize()]).is_err());
        assert!(CmaEs::new(vec![], 1.0, CmaOptions::default()).is_err());
        assert!(CmaEs::new(vec![0.0], -1.0, CmaOptions::default()).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn results_do_not_depend_on_thread_count() {
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                // n > ROW_BLOCK so the parallel loops really split.
                let mut es = CmaEs::new(
                    vec![0.5; 600],
                    0.3,
                    CmaOptions {
                        popsize: Some(8),
                        ..Default::default()
                    },
                )
                .unwrap();
                drive(&mut es, 3);
                (es.mean().to_vec(), es.sigma())
            })
        };
        assert_eq!(run(1), run(2));
    }
}
