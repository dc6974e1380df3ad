//! `[policy]`: the policy network's inference and a PPO-sized batch update.
use super::report::{figure, Section};
use super::BenchOptions;
use crate::task::foraging::{ACT_DIM, OBS_DIM};
use forage_policy::{BatchWorkspace, Mlp, PackedMlp, Scratch};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;

/// `n` pseudo-random rows of `dim` values in [lo, hi), deterministic.
fn random_rows(n: usize, dim: usize, lo: f64, hi: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n * dim).map(|_| rng.random_range(lo..hi)).collect()
}

/// Policy network: single inferences/s and a batch-2048 forward + backward.
pub fn bench_policy(opts: &BenchOptions) -> Section {
    let sizes = [OBS_DIM, 64, 64, ACT_DIM];
    let mut mlp = Mlp::new(&sizes);
    mlp.init(3);
    const SETS: usize = 256;
    let xs = random_rows(SETS, OBS_DIM, -1.0, 1.0, 11);
    let n_inf = opts.scale(50_000);
    let batch = 2048;
    let xb = random_rows(batch, OBS_DIM, -1.0, 1.0, 12);
    let dout = random_rows(batch, ACT_DIM, -1.0, 1.0, 13);
    let n_upd = opts.scale(30);
    let mut grad = vec![0.0; mlp.n_params()];
    let mut ws = BatchWorkspace::new();
    let mut s = Scratch::new(&mlp);
    let mut out = [0.0; ACT_DIM];
    let packed = PackedMlp::new(&mlp);
    let mut inf = Vec::new();
    let mut inf_packed = Vec::new();
    let mut upd = Vec::new();
    for _ in 0..opts.repeats {
        for (packed_run, rates) in [(false, &mut inf), (true, &mut inf_packed)] {
            let mut sink = 0.0;
            let t = Instant::now();
            for k in 0..n_inf {
                let x = &xs[(k % SETS) * OBS_DIM..(k % SETS + 1) * OBS_DIM];
                if packed_run {
                    packed.forward_with(&mut s, black_box(x), &mut out);
                } else {
                    mlp.forward_with(&mut s, black_box(x), &mut out);
                }
                sink += out[0];
            }
            rates.push(n_inf as f64 / t.elapsed().as_secs_f64());
            black_box(sink);
        }

        let t = Instant::now();
        for _ in 0..n_upd {
            grad.fill(0.0);
            black_box(mlp.forward_batch(&mut ws, black_box(&xb), batch));
            mlp.backward(&mut ws, &dout, &mut grad, None);
            black_box(&grad);
        }
        upd.push(1e3 * t.elapsed().as_secs_f64() / n_upd as f64);
    }
    let us: Vec<f64> = inf.iter().map(|r| 1e6 / r).collect();
    let us_packed: Vec<f64> = inf_packed.iter().map(|r| 1e6 / r).collect();
    Section {
        name: "policy".to_string(),
        setup: format!(
            "MLP 6-64-64-3 tanh ({} params, f64), 1 thread",
            mlp.n_params()
        ),
        figures: vec![
            figure("policy inferences/s (single input)", "inf/s", inf),
            figure("policy inference", "µs", us),
            figure(
                "policy inferences/s (packed, MlpDriver)",
                "inf/s",
                inf_packed,
            ),
            figure("policy inference (packed)", "µs", us_packed),
            figure("batch-2048 forward + backward (PPO)", "ms", upd),
        ],
    }
}
