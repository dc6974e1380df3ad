//! Times CMA-ES generations at the policy's dimension:
//! `cargo run --release -p forage-learn --example bench_cma [n] [lambda]`.

use forage_learn::bench::{bench_cma, bench_generation};
use forage_learn::{CmaEs, CmaMode};
use std::time::Instant;

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let n = args.first().copied().unwrap_or(4803);
    let lambda = args.get(1).copied().unwrap_or(8);
    for mode in [CmaMode::Sep, CmaMode::Full] {
        let b = bench_generation(n, lambda, mode, 5, true);
        println!(
            "{mode:?}: n={} λ={} generation {:.4} s, eigendecomposition {:.2} s every {} generations, amortised {:.4} s/generation",
            b.n, b.lambda, b.generation_s, b.eigen_s, b.eigen_gap, b.amortised_s
        );
        // Checkpoint size and save/load time.
        let es = bench_cma(n, lambda, mode);
        let path = std::env::temp_dir().join(format!("bench_cma_{}.ckpt", std::process::id()));
        let t = Instant::now();
        es.save(&path).unwrap();
        let save_s = t.elapsed().as_secs_f64();
        let size = std::fs::metadata(&path).unwrap().len();
        let t = Instant::now();
        let _ = CmaEs::load(&path).unwrap();
        let load_s = t.elapsed().as_secs_f64();
        std::fs::remove_file(&path).unwrap();
        println!(
            "{mode:?}: checkpoint {:.1} MB, save {save_s:.2} s, load {load_s:.2} s",
            size as f64 / 1e6
        );
    }
}
