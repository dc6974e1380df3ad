//! Times CMA-ES generations at the policy's dimension:
//! `cargo run --release -p forage-learn --example bench_cma [n] [lambda]`.

use forage_learn::{bench_generation, CmaMode};

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let n = args.first().copied().unwrap_or(4803);
    let lambda = args.get(1).copied().unwrap_or(8);
    for mode in [CmaMode::Sep, CmaMode::Full] {
        let b = bench_generation(n, lambda, mode, 5, true);
        println!(
            "{mode:?}: n={} λ={} generation {:.4} s, eigendecomposition {:.2} s every {} generations, amortised {:.4} s/generation",
            b.n, b.lambda, b.generation_s, b.eigen_s, b.eigen_gap, b.amortised_s
        );
    }
}
