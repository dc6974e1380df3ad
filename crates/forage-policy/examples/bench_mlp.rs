//! Times the policy network: `cargo run --release -p forage-policy --example bench_mlp`.

use forage_policy::{BatchWorkspace, Mlp, Scratch, DEFAULT_SIZES};
use std::time::Instant;

fn main() {
    let mut m = Mlp::new(&DEFAULT_SIZES);
    m.init(1);
    let mut s = Scratch::new(&m);
    let mut x = [0.1, -0.2, 0.3, 0.4, -0.5, 0.6];
    let mut y = [0.0; 3];
    let n = 200_000;
    let t = Instant::now();
    for i in 0..n {
        x[0] = (i % 100) as f64 * 0.01;
        m.forward_with(&mut s, &x, &mut y);
    }
    let dt = t.elapsed().as_secs_f64();
    println!(
        "single forward: {:.2} µs ({:.0} inferences/s), y0 = {:.3}",
        dt / n as f64 * 1e6,
        n as f64 / dt,
        y[0]
    );
    let batch = 2048;
    let xb: Vec<f64> = (0..batch * 6)
        .map(|i| ((i * 37) % 101) as f64 / 50.0 - 1.0)
        .collect();
    let dout = vec![0.01; batch * 3];
    let mut grad = vec![0.0; m.n_params()];
    let mut ws = BatchWorkspace::new();
    let reps = 50;
    let t = Instant::now();
    for _ in 0..reps {
        m.forward_batch(&mut ws, &xb, batch);
        m.backward(&mut ws, &dout, &mut grad, None);
    }
    let dt = t.elapsed().as_secs_f64() / reps as f64;
    println!("batch {batch} forward + backward: {:.2} ms", dt * 1e3);
}
