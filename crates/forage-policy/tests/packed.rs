//! The packed forward pass ([`PackedMlp`]) gives the same bits as
//! [`Mlp::forward`] on random networks of many shapes and every activation.
use forage_policy::{Activation, Mlp, PackedMlp, Scratch, DEFAULT_SIZES};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Random parameters of magnitude up to `scale`, inputs up to 3: large enough
/// that tanh saturates on some neurons and not on others.
fn check(sizes: &[usize], acts: &[Activation], seed: u64, scale: f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut m = Mlp::with_activations(sizes, acts).unwrap();
    let p: Vec<f64> = (0..m.n_params())
        .map(|_| rng.random_range(-scale..scale))
        .collect();
    m.set_flat(&p);
    let packed = PackedMlp::new(&m);
    assert_eq!(packed.input_dim(), m.input_dim());
    assert_eq!(packed.output_dim(), m.output_dim());
    // A scratch sized for nothing: the packed pass must grow it.
    let mut s = Scratch::default();
    for _ in 0..10 {
        let x: Vec<f64> = (0..sizes[0]).map(|_| rng.random_range(-3.0..3.0)).collect();
        let mut want = vec![0.0; m.output_dim()];
        let mut got = vec![f64::NAN; m.output_dim()];
        m.forward(&x, &mut want);
        packed.forward_with(&mut s, &x, &mut got);
        assert_eq!(bits(&got), bits(&want), "sizes {sizes:?} acts {acts:?}");
    }
}

#[test]
fn packed_forward_is_bitwise_mlp_forward() {
    use Activation::{Linear, Tanh};
    let shapes: &[&[usize]] = &[
        &DEFAULT_SIZES,
        &[6, 7, 5, 3],
        &[3, 1, 9],
        &[1, 1],
        &[5, 8, 4],
        &[2, 12, 13, 17],
        &[9, 33, 2],
        &[4, 16, 11, 6],
    ];
    let mut seed = 0;
    for &sizes in shapes {
        let n = sizes.len() - 1;
        // Every activation on every layer: all tanh, all linear, the usual
        // tanh hidden + linear output, and the reverse.
        let mut patterns = vec![vec![Tanh; n], vec![Linear; n]];
        let mut usual = vec![Tanh; n];
        usual[n - 1] = Linear;
        let reverse: Vec<_> = usual
            .iter()
            .map(|&a| if a == Tanh { Linear } else { Tanh })
            .collect();
        patterns.push(usual);
        patterns.push(reverse);
        for acts in &patterns {
            for scale in [0.05, 0.5, 2.0] {
                seed += 1;
                check(sizes, acts, seed, scale);
            }
        }
    }
}

/// The packed copy is a snapshot: changing the network afterwards does not
/// change it, and packing again follows the change.
#[test]
fn packed_copy_is_a_snapshot() {
    let mut m = Mlp::new(&DEFAULT_SIZES);
    m.init(3);
    let packed = PackedMlp::new(&m);
    let x = [0.3, -0.2, 0.1, 0.5, -0.7, 0.9];
    let mut s = Scratch::new(&m);
    let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
    packed.forward_with(&mut s, &x, &mut a);
    for w in m.flat_mut() {
        *w *= 1.5;
    }
    packed.forward_with(&mut s, &x, &mut b);
    assert_eq!(bits(&a), bits(&b));
    PackedMlp::new(&m).forward_with(&mut s, &x, &mut b);
    let mut want = [0.0; 3];
    m.forward(&x, &mut want);
    assert_eq!(bits(&b), bits(&want));
    assert_ne!(bits(&a), bits(&b));
}
