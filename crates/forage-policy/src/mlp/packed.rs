//! A forward-only copy of an [`Mlp`] with its weights laid out for speed.
//!
//! [`Mlp`] keeps each neuron's weights together (row-major per output), so a
//! forward pass over several neurons at once reads their weights with strides.
//! [`PackedMlp`] interleaves them instead: for a block of neurons, the weights of
//! input `j` sit side by side, and the block's multiply–adds compile to packed
//! SIMD operations (SSE2 on any x86-64) without changing the arithmetic — each
//! neuron's sum still starts from its bias and adds `w[o][j] * x[j]` in input
//! order, one rounding per multiply and one per add (no fused multiply–add), and
//! the activation is the same function. The output is therefore the same bits as
//! [`Mlp::forward`].
//!
//! The copy does not follow later changes to the network's parameters
//! ([`Mlp::flat_mut`], [`Mlp::set_flat`]): build it where the network is fixed,
//! e.g. in a driver that runs one network for whole episodes.

use super::{Activation, Mlp, Scratch};

/// Neurons per block: eight sums fill four SSE2 registers, leaving room for
/// the weights and the broadcast input.
const WIDE: usize = 8;
/// The last block of a layer whose width leaves at most this many neurons over
/// (the policy's 3 actions): padding those to [`WIDE`] would double the work.
const NARROW: usize = 4;

/// One layer, packed.
#[derive(Clone, Debug, PartialEq)]
struct Layer {
    n_in: usize,
    n_out: usize,
    act: Activation,
    /// Number of [`WIDE`] blocks; a [`NARROW`] block follows when `narrow`.
    wide: usize,
    narrow: bool,
    /// Block after block: the block's `L` biases, then for each input `j` the
    /// `L` weights `w[o][j]` of its neurons. Lanes past `n_out` (padding of the
    /// last block) are zero and never read out.
    data: Vec<f64>,
}

/// A forward-only copy of an [`Mlp`] whose single-input forward pass gives the
/// same bits as [`Mlp::forward`] in fewer instructions (see the module docs).
#[derive(Clone, Debug, PartialEq)]
pub struct PackedMlp {
    layers: Vec<Layer>,
    input_dim: usize,
    output_dim: usize,
    max_width: usize,
    /// The CPU has AVX: the same loop compiled for it does a block's eight
    /// lanes in two multiplies and two adds instead of four and four.
    avx: bool,
}

/// Whether this CPU runs AVX instructions (checked once, when packing).
fn has_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

impl PackedMlp {
    /// A packed copy of `mlp`'s current parameters.
    pub fn new(mlp: &Mlp) -> PackedMlp {
        let layers = (0..mlp.n_layers())
            .map(|l| {
                let (n_in, n_out) = (mlp.sizes[l], mlp.sizes[l + 1]);
                let off = mlp.offsets[l];
                let w = &mlp.params[off..off + n_in * n_out];
                let b = &mlp.params[off + n_in * n_out..off + n_in * n_out + n_out];
                let rest = n_out % WIDE;
                let (wide, narrow) = match rest {
                    0 => (n_out / WIDE, false),
                    r if r <= NARROW => (n_out / WIDE, true),
                    _ => (n_out / WIDE + 1, false),
                };
                let lanes = std::iter::repeat_n(WIDE, wide).chain(narrow.then_some(NARROW));
                let mut data = Vec::new();
                let mut o0 = 0;
                for lanes in lanes {
                    // The neurons o0..o0 + lanes; those past n_out are zero padding.
                    let real = |k: usize| o0 + k < n_out;
                    for k in 0..lanes {
                        data.push(if real(k) { b[o0 + k] } else { 0.0 });
                    }
                    for j in 0..n_in {
                        for k in 0..lanes {
                            data.push(if real(k) { w[(o0 + k) * n_in + j] } else { 0.0 });
                        }
                    }
                    o0 += lanes;
                }
                Layer {
                    n_in,
                    n_out,
                    act: mlp.activations[l],
                    wide,
                    narrow,
                    data,
                }
            })
            .collect();
        PackedMlp {
            layers,
            input_dim: mlp.input_dim(),
            output_dim: mlp.output_dim(),
            max_width: mlp.max_width(),
            avx: has_avx(),
        }
    }

    /// Input dimension.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// Output dimension.
    pub fn output_dim(&self) -> usize {
        self.output_dim
    }

    /// Single-input forward pass with caller-owned buffers (grown if needed):
    /// the same bits as [`Mlp::forward_with`] on the network it was built from.
    /// `x.len()` must be the input size and `out.len()` the output size
    /// (panics otherwise).
    pub fn forward_with(&self, s: &mut Scratch, x: &[f64], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if self.avx {
            // SAFETY: `avx` is set only where the CPU has AVX.
            return unsafe { self.forward_avx(s, x, out) };
        }
        self.forward_portable(s, x, out);
    }

    /// The forward pass for the baseline target (SSE2 on x86-64).
    fn forward_portable(&self, s: &mut Scratch, x: &[f64], out: &mut [f64]) {
        self.forward_body(s, x, out);
    }

    /// The forward pass compiled for AVX: the same operations in the same
    /// order on wider registers (AVX alone has no fused multiply–add), so the
    /// same bits.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    fn forward_avx(&self, s: &mut Scratch, x: &[f64], out: &mut [f64]) {
        self.forward_body(s, x, out);
    }

    #[inline(always)]
    fn forward_body(&self, s: &mut Scratch, x: &[f64], out: &mut [f64]) {
        assert_eq!(x.len(), self.input_dim, "PackedMlp::forward: input length");
        assert_eq!(
            out.len(),
            self.output_dim,
            "PackedMlp::forward: output length"
        );
        if s.a.len() < self.max_width {
            s.a.resize(self.max_width, 0.0);
            s.b.resize(self.max_width, 0.0);
        }
        s.a[..x.len()].copy_from_slice(x);
        let n_layers = self.layers.len();
        for (l, layer) in self.layers.iter().enumerate() {
            let input = &s.a[..layer.n_in];
            let dst: &mut [f64] = if l + 1 == n_layers {
                &mut *out
            } else {
                &mut s.b[..layer.n_out]
            };
            let (wide, narrow) = layer.data.split_at(layer.wide * WIDE * (layer.n_in + 1));
            let mut o = 0;
            for block in wide.chunks_exact(WIDE * (layer.n_in + 1)) {
                let z = block_sums::<WIDE>(block, input);
                emit(layer.act, &z, &mut dst[o..]);
                o += WIDE;
            }
            if layer.narrow {
                let z = block_sums::<NARROW>(narrow, input);
                emit(layer.act, &z, &mut dst[o..]);
            }
            if l + 1 < n_layers {
                std::mem::swap(&mut s.a, &mut s.b);
            }
        }
    }
}

/// The pre-activations of one block of `L` neurons: each lane from its bias,
/// plus its weight times each input, in input order.
#[inline(always)]
fn block_sums<const L: usize>(block: &[f64], input: &[f64]) -> [f64; L] {
    let (bias, weights) = block.split_at(L);
    let mut z = [0.0; L];
    z.copy_from_slice(bias);
    let (rows, _) = weights.as_chunks::<L>();
    for (w, &xj) in rows.iter().zip(input) {
        for k in 0..L {
            z[k] += w[k] * xj;
        }
    }
    z
}

/// Writes the activations of a block's real lanes (those `dst` has room for).
#[inline(always)]
fn emit(act: Activation, z: &[f64], dst: &mut [f64]) {
    for (d, &z) in dst.iter_mut().zip(z) {
        *d = act.apply(z);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Both compiled forms (baseline and, where the CPU has it, AVX) give the
    /// bits of Mlp::forward, whichever one `forward_with` picks here.
    #[test]
    fn every_compiled_form_is_bitwise_mlp_forward() {
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for sizes in [vec![6, 64, 64, 3], vec![6, 7, 5, 3], vec![2, 13, 12, 9]] {
            let mut m = Mlp::new(&sizes);
            let p: Vec<f64> = (0..m.n_params())
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            m.set_flat(&p);
            let packed = PackedMlp::new(&m);
            let mut s = Scratch::new(&m);
            for _ in 0..20 {
                let x: Vec<f64> = (0..sizes[0]).map(|_| rng.random_range(-3.0..3.0)).collect();
                let mut want = vec![0.0; m.output_dim()];
                m.forward(&x, &mut want);
                let mut got = vec![f64::NAN; m.output_dim()];
                packed.forward_portable(&mut s, &x, &mut got);
                assert_eq!(bits(&got), bits(&want), "portable, sizes {sizes:?}");
                #[cfg(target_arch = "x86_64")]
                if has_avx() {
                    got.fill(f64::NAN);
                    // SAFETY: the CPU has AVX (checked just above).
                    unsafe { packed.forward_avx(&mut s, &x, &mut got) };
                    assert_eq!(bits(&got), bits(&want), "avx, sizes {sizes:?}");
                }
            }
        }
    }
}
