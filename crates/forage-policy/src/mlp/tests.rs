use super::*;

fn rand_vec(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

#[test]
fn default_has_4803_params_and_layout() {
    let m = Mlp::new(&DEFAULT_SIZES);
    assert_eq!(m.n_params(), 4803);
    assert_eq!(Mlp::count_params(&DEFAULT_SIZES), 4803);
    assert_eq!(m.layer_offset(0), 0);
    assert_eq!(m.layer_offset(1), 6 * 64 + 64);
    assert_eq!(m.layer_offset(2), 448 + 64 * 64 + 64);
    assert_eq!(
        m.activations(),
        &[Activation::Tanh, Activation::Tanh, Activation::Linear]
    );
}

#[test]
fn layout_is_row_major_weights_then_bias() {
    // 2 → 2 linear: y = W x + b; set W = [[1,2],[3,4]], b = [5,6].
    let mut m = Mlp::with_activations(&[2, 2], &[Activation::Linear]).unwrap();
    m.set_flat(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let mut y = [0.0; 2];
    m.forward(&[10.0, 100.0], &mut y);
    assert_eq!(
        y,
        [
            1.0 * 10.0 + 2.0 * 100.0 + 5.0,
            3.0 * 10.0 + 4.0 * 100.0 + 6.0
        ]
    );
}

#[test]
fn init_is_seeded_and_bounded() {
    let mut a = Mlp::new(&DEFAULT_SIZES);
    let mut b = Mlp::new(&DEFAULT_SIZES);
    a.init(7);
    b.init(7);
    assert_eq!(a.flat(), b.flat());
    b.init(8);
    assert_ne!(a.flat(), b.flat());
    let lim0 = (6.0f64 / 70.0).sqrt();
    assert!(a.flat()[..384].iter().all(|w| w.abs() <= lim0));
    assert!(a.flat()[384..448].iter().all(|&b| b == 0.0));
    assert!(a.flat()[..384].iter().any(|w| w.abs() > 0.5 * lim0));
}

#[test]
fn set_flat_roundtrip_and_wrong_length() {
    let mut m = Mlp::new(&DEFAULT_SIZES);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let p = rand_vec(&mut rng, m.n_params(), 1.0);
    m.set_flat(&p);
    assert_eq!(m.flat(), &p[..]);
    assert_eq!(
        m.try_set_flat(&p[1..]),
        Err(MlpError::WrongLength {
            got: 4802,
            expected: 4803
        })
    );
    assert!(Mlp::try_new(&[6]).is_err());
    assert!(Mlp::try_new(&[6, 0, 3]).is_err());
}

#[test]
fn batch_forward_matches_single_forward() {
    let mut m = Mlp::new(&DEFAULT_SIZES);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let p = rand_vec(&mut rng, m.n_params(), 0.3);
    m.set_flat(&p);
    let batch = 5;
    let x = rand_vec(&mut rng, batch * 6, 1.0);
    let mut ws = BatchWorkspace::new();
    let yb = m.forward_batch(&mut ws, &x, batch).to_vec();
    let mut s = Scratch::new(&m);
    for i in 0..batch {
        let mut y = [0.0; 3];
        m.forward_with(&mut s, &x[i * 6..(i + 1) * 6], &mut y);
        for k in 0..3 {
            assert!(
                (y[k] - yb[i * 3 + k]).abs() < 1e-12,
                "{} vs {}",
                y[k],
                yb[i * 3 + k]
            );
        }
    }
}

/// L = Σ c ∘ f(x; θ) for fixed random c, so dL/dy = c.
fn loss(m: &Mlp, x: &[f64], batch: usize, c: &[f64]) -> f64 {
    let mut ws = BatchWorkspace::new();
    let y = m.forward_batch(&mut ws, x, batch);
    y.iter().zip(c).map(|(a, b)| a * b).sum()
}

fn gradient_check(sizes: &[usize], acts: &[Activation], seed: u64) {
    let mut m = Mlp::with_activations(sizes, acts).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let p = rand_vec(&mut rng, m.n_params(), 0.5);
    m.set_flat(&p);
    let batch = 3;
    let x = rand_vec(&mut rng, batch * m.input_dim(), 1.0);
    let c = rand_vec(&mut rng, batch * m.output_dim(), 1.0);
    let mut ws = BatchWorkspace::new();
    m.forward_batch(&mut ws, &x, batch);
    let mut grad = vec![f64::NAN; m.n_params()];
    let mut dx = vec![f64::NAN; x.len()];
    m.backward(&mut ws, &c, &mut grad, Some(&mut dx));
    let h = 1e-5;
    let check = |analytic: f64, numeric: f64, what: &str| {
        let tol = 1e-7 * (1.0 + numeric.abs());
        assert!(
            (analytic - numeric).abs() < tol,
            "{what}: analytic {analytic} numeric {numeric}"
        );
    };
    // Every parameter of every block (weights and biases of each layer).
    for (j, &g) in grad.iter().enumerate() {
        let mut mp = m.clone();
        mp.flat_mut()[j] += h;
        let lp = loss(&mp, &x, batch, &c);
        mp.flat_mut()[j] -= 2.0 * h;
        let lm = loss(&mp, &x, batch, &c);
        check(g, (lp - lm) / (2.0 * h), &format!("param {j}"));
    }
    for j in 0..x.len() {
        let mut xp = x.clone();
        xp[j] += h;
        let lp = loss(&m, &xp, batch, &c);
        xp[j] -= 2.0 * h;
        let lm = loss(&m, &xp, batch, &c);
        check(dx[j], (lp - lm) / (2.0 * h), &format!("input {j}"));
    }
}

#[test]
fn gradient_check_small_net_all_params() {
    gradient_check(
        &[3, 5, 4, 2],
        &[Activation::Tanh, Activation::Tanh, Activation::Linear],
        3,
    );
    gradient_check(&[4, 3], &[Activation::Tanh], 4);
}

#[test]
fn gradient_check_default_net_all_params() {
    gradient_check(
        &DEFAULT_SIZES,
        &[Activation::Tanh, Activation::Tanh, Activation::Linear],
        5,
    );
}

#[test]
fn backward_without_dinput_gives_same_grad() {
    let mut m = Mlp::new(&[3, 4, 2]);
    m.init(9);
    let x = [0.1, -0.2, 0.3, 0.5, 0.4, -0.6];
    let c = [1.0, -1.0, 0.5, 2.0];
    let mut ws = BatchWorkspace::new();
    let mut g1 = vec![0.0; m.n_params()];
    let mut g2 = vec![0.0; m.n_params()];
    let mut dx = vec![0.0; 6];
    m.forward_batch(&mut ws, &x, 2);
    m.backward(&mut ws, &c, &mut g1, Some(&mut dx));
    m.forward_batch(&mut ws, &x, 2);
    m.backward(&mut ws, &c, &mut g2, None);
    assert_eq!(g1, g2);
    assert!(g1.iter().any(|&g| g != 0.0));
}

/// The single-input forward (four neurons at a time) gives the same bits as one
/// neuron at a time, bias first then inputs in order, also on widths that are not
/// multiples of four.
#[test]
fn forward_is_bitwise_the_plain_neuron_loop() {
    for sizes in [vec![6, 64, 64, 3], vec![6, 7, 5, 3], vec![3, 1, 9]] {
        let mut m = Mlp::new(&sizes);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let p = rand_vec(&mut rng, m.n_params(), 0.3);
        m.set_flat(&p);
        let mut s = Scratch::new(&m);
        for _ in 0..20 {
            let x = rand_vec(&mut rng, sizes[0], 2.0);
            let mut y = vec![0.0; *sizes.last().unwrap()];
            m.forward_with(&mut s, &x, &mut y);
            let mut a = x.clone();
            for l in 0..m.n_layers() {
                let (n_in, n_out) = (sizes[l], sizes[l + 1]);
                let off = m.offsets[l];
                let (w, b) = (&m.params[off..], &m.params[off + n_in * n_out..]);
                a = (0..n_out)
                    .map(|o| {
                        let mut z = b[o];
                        for j in 0..n_in {
                            z += w[o * n_in + j] * a[j];
                        }
                        m.activations[l].apply(z)
                    })
                    .collect();
            }
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&y), bits(&a), "sizes {sizes:?}");
        }
    }
}
