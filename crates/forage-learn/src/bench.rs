//! Benchmarks of the optimisers, for the root crate's `bench` command and the
//! `bench_cma` example: timings on cheap synthetic problems, nothing learnt.

use crate::cmaes::{CmaError, CmaEs, CmaMode, CmaOptions};
use crate::strategy::AskTell;
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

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

/// The benchmarks' CMA-ES: dimension `n`, population `lambda`, x₀ = 0,
/// σ = 0.1, seed 1.
pub fn bench_cma(n: usize, lambda: usize, mode: CmaMode) -> CmaEs {
    CmaEs::new(
        vec![0.0; n],
        0.1,
        CmaOptions {
            popsize: Some(lambda),
            mode,
            seed: 1,
        },
    )
    .expect("valid benchmark parameters")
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
    let mut es = bench_cma(n, lambda, mode);
    let gens = generations.max(1);
    let t = Instant::now();
    for _ in 0..gens {
        // Keep the lazy eigendecomposition out of the ordinary timing.
        es.postpone_eigen();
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
    let gap = es.strategy().eigen_gap;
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
    let io = |error| CmaError::Io {
        path: dir.to_path_buf(),
        error,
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

/// Mean seconds of one generation (ask + tell, sphere fitness) of any
/// strategy over `generations` generations: the optimiser's own cost, for
/// comparing strategies at the policy's dimension.
pub fn bench_ask_tell<S: AskTell>(s: &mut S, generations: usize) -> f64 {
    let gens = generations.max(1);
    let t = Instant::now();
    for _ in 0..gens {
        let pop = s.ask();
        let f: Vec<f64> = pop.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
        s.tell(&f).expect("population size matches");
    }
    t.elapsed().as_secs_f64() / gens as f64
}
