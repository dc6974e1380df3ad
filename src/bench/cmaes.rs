//! `[cmaes]`: CMA-ES generations, the eigendecomposition and checkpoint writes.
use super::report::{derived, figure, stats, Section};
use super::setup::on_threads;
use super::BenchOptions;
use crate::task::foraging::{ACT_DIM, OBS_DIM};
use forage_learn::{bench_checkpoint, bench_generation, CmaMode};
use forage_policy::Mlp;

/// CMA-ES figures that other sections reuse.
pub(super) struct CmaFigures {
    /// The `[cmaes]` section itself.
    pub(super) section: Section,
    /// Median full-CMA generation on all cores (s).
    pub(super) full_gen_all_s: f64,
    /// Eigendecomposition amortised per generation (s), if it was measured.
    pub(super) eig_per_gen_s: Option<f64>,
}

/// CMA-ES at the policy's dimension: generation time (full and sep, 1 thread and
/// full on all cores) and, unless quick, the full eigendecomposition.
pub(super) fn bench_cmaes(opts: &BenchOptions) -> CmaFigures {
    let n = Mlp::count_params(&[OBS_DIM, 64, 64, ACT_DIM]);
    let lambda = 8;
    let gens = if opts.quick { 1 } else { 3 };
    let reps = if opts.quick { 2 } else { 5 };
    let mut full1 = Vec::new();
    let mut sep1 = Vec::new();
    let mut full_all = Vec::new();
    let mut gap = 1;
    for _ in 0..reps {
        let b = on_threads(1, || {
            bench_generation(n, lambda, CmaMode::Full, gens, false)
        });
        gap = b.eigen_gap;
        full1.push(1e3 * b.generation_s);
        let b = on_threads(1, || {
            bench_generation(n, lambda, CmaMode::Sep, gens * 10, false)
        });
        sep1.push(1e3 * b.generation_s);
        let b = on_threads(0, || {
            bench_generation(n, lambda, CmaMode::Full, gens, false)
        });
        full_all.push(1e3 * b.generation_s);
    }
    let mut figures = vec![
        figure("full CMA-ES generation (ask + tell)", "ms", full1),
        figure("full CMA-ES generation, all cores", "ms", full_all.clone()),
        figure("sep-CMA-ES generation (ask + tell)", "ms", sep1),
    ];
    let mut eig_per_gen_s = None;
    let mut setup = format!(
        "n = {n}, λ = {lambda}, sphere fitness, 1 thread unless stated; eigendecomposition every {gap} generations"
    );
    if opts.quick {
        setup.push_str("; eigendecomposition skipped in --quick");
    } else {
        // One sample: it takes tens of seconds (faer, sequential).
        let b = on_threads(1, || bench_generation(n, lambda, CmaMode::Full, 1, true));
        figures.push(derived(
            "full eigendecomposition (1 sample)",
            "s",
            b.eigen_s,
            b.eigen_s,
            b.eigen_s,
        ));
        let per = b.eigen_s / b.eigen_gap.max(1) as f64;
        figures.push(derived(
            "  … amortised per generation",
            "ms",
            1e3 * per,
            1e3 * per,
            1e3 * per,
        ));
        eig_per_gen_s = Some(per);
        // Checkpoint writes (synced to disk), 3 samples of each kind.
        let dir = std::env::temp_dir().join(format!("forage-bench-ckpt-{}", std::process::id()));
        let runs: Vec<_> = (0..3)
            .filter_map(|_| bench_checkpoint(n, &dir).ok())
            .collect();
        let _ = std::fs::remove_dir_all(&dir);
        if let Some(b) = runs.first() {
            let mb = |x: u64| x as f64 / 1e6;
            setup.push_str(&format!(
                "; checkpoint {:.0} MB with the eigenbasis inline, {:.0} MB with it in a file of its own",
                mb(b.inline_bytes),
                mb(b.shared_bytes)
            ));
            let col = |f: fn(&forage_learn::CheckpointBench) -> f64| -> Vec<f64> {
                runs.iter().map(|b| 1e3 * f(b)).collect()
            };
            figures.push(figure(
                "checkpoint write, eigenbasis inline",
                "ms",
                col(|b| b.inline_s),
            ));
            figures.push(figure(
                "checkpoint write + new eigenbasis file",
                "ms",
                col(|b| b.new_basis_s),
            ));
            figures.push(figure(
                "checkpoint write, eigenbasis file current",
                "ms",
                col(|b| b.shared_basis_s),
            ));
        }
    }
    let (fa, _, _) = stats(full_all);
    CmaFigures {
        section: Section {
            name: "cmaes".to_string(),
            setup,
            figures,
        },
        full_gen_all_s: fa / 1e3,
        eig_per_gen_s,
    }
}
