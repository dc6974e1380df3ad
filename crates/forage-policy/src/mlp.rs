//! The multi-layer perceptron.
//!
//! Parameter layout of the flat vector, layer by layer (layer `l` maps
//! `sizes[l]` inputs to `sizes[l + 1]` outputs): first the weight matrix `W_l`
//! row-major with shape `(sizes[l + 1], sizes[l])` — so `W_l[o][i]` is at
//! `offset_l + o * sizes[l] + i` — then the bias `b_l` of length `sizes[l + 1]`.
//! Layer `l` computes `y = act_l(W_l x + b_l)`; hidden layers use tanh, the last
//! layer is linear.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;

mod packed;
pub use packed::PackedMlp;

/// The paper's architecture: 6 observations → 64 tanh → 64 tanh → 3 actions.
pub const DEFAULT_SIZES: [usize; 4] = [6, 64, 64, 3];

/// Scale of the last layer's initial weights relative to Glorot: a small first
/// output keeps the initial policy close to "do nothing", as CleanRL does for
/// the actor's last layer (orthogonal, gain 0.01).
const OUTPUT_INIT_SCALE: f64 = 0.01;

/// A layer's activation function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// Hyperbolic tangent.
    Tanh,
    /// Identity.
    Linear,
}

impl Activation {
    /// The name used in policy files.
    pub fn name(self) -> &'static str {
        match self {
            Activation::Tanh => "tanh",
            Activation::Linear => "linear",
        }
    }

    /// Parses a name used in policy files.
    pub fn from_name(name: &str) -> Option<Activation> {
        match name {
            "tanh" => Some(Activation::Tanh),
            "linear" => Some(Activation::Linear),
            _ => None,
        }
    }

    #[inline]
    fn apply(self, z: f64) -> f64 {
        match self {
            Activation::Tanh => z.tanh(),
            Activation::Linear => z,
        }
    }

    /// Derivative expressed through the activation's output `a = act(z)`.
    #[inline]
    fn derivative_from_output(self, a: f64) -> f64 {
        match self {
            Activation::Tanh => 1.0 - a * a,
            Activation::Linear => 1.0,
        }
    }
}

/// Why an architecture or a parameter vector was rejected.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MlpError {
    /// Fewer than two layer sizes, or a zero size.
    #[error("layer sizes {0:?}: need at least two sizes, all positive")]
    BadSizes(Vec<usize>),
    /// The number of activations is not the number of layers.
    #[error("{got} activations given for {layers} layers")]
    BadActivations {
        /// Activations given.
        got: usize,
        /// Layers (sizes.len() - 1).
        layers: usize,
    },
    /// A flat vector of the wrong length.
    #[error("parameter vector has {got} values, the architecture needs {expected}")]
    WrongLength {
        /// Values given.
        got: usize,
        /// Values expected.
        expected: usize,
    },
}

/// A fully connected network with `f64` parameters in one flat vector.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    sizes: Vec<usize>,
    activations: Vec<Activation>,
    params: Vec<f64>,
    /// Offset of each layer's weights in `params` (biases follow the weights).
    offsets: Vec<usize>,
}

/// Buffers for the single-input forward pass; keep one per thread and reuse it.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    a: Vec<f64>,
    b: Vec<f64>,
}

impl Scratch {
    /// Buffers large enough for `mlp`.
    pub fn new(mlp: &Mlp) -> Scratch {
        let w = mlp.max_width();
        Scratch {
            a: vec![0.0; w],
            b: vec![0.0; w],
        }
    }
}

thread_local! {
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// Activations of a batched forward pass, kept for the backward pass.
///
/// Matrices are row-major with one row per sample.
#[derive(Clone, Debug, Default)]
pub struct BatchWorkspace {
    batch: usize,
    /// `acts[0]` is the input, `acts[l + 1]` the output of layer `l`.
    acts: Vec<Vec<f64>>,
    /// Gradient w.r.t. the current layer's pre-activation and output.
    delta: Vec<f64>,
    delta_prev: Vec<f64>,
}

impl BatchWorkspace {
    /// An empty workspace; it grows on first use.
    pub fn new() -> BatchWorkspace {
        BatchWorkspace::default()
    }

    /// The batch size of the last forward pass.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// The output of the last forward pass, `batch × sizes.last()` row-major.
    pub fn output(&self) -> &[f64] {
        self.acts.last().map(|v| v.as_slice()).unwrap_or(&[])
    }
}

impl Mlp {
    /// A network with tanh hidden layers and a linear output, initialised with
    /// seed 0 (see [`Mlp::init`]). Panics on invalid sizes; use
    /// [`Mlp::try_new`] for untrusted input.
    pub fn new(sizes: &[usize]) -> Mlp {
        match Mlp::try_new(sizes) {
            Ok(m) => m,
            Err(e) => panic!("Mlp::new: {e}"),
        }
    }

    /// Like [`Mlp::new`] but returns an error on invalid sizes.
    pub fn try_new(sizes: &[usize]) -> Result<Mlp, MlpError> {
        let n_layers = sizes.len().saturating_sub(1);
        let mut acts = vec![Activation::Tanh; n_layers];
        if let Some(last) = acts.last_mut() {
            *last = Activation::Linear;
        }
        let mut m = Mlp::with_activations(sizes, &acts)?;
        m.init(0);
        Ok(m)
    }

    /// A zero-initialised network with explicit per-layer activations.
    pub fn with_activations(sizes: &[usize], activations: &[Activation]) -> Result<Mlp, MlpError> {
        if sizes.len() < 2 || sizes.contains(&0) {
            return Err(MlpError::BadSizes(sizes.to_vec()));
        }
        if activations.len() != sizes.len() - 1 {
            return Err(MlpError::BadActivations {
                got: activations.len(),
                layers: sizes.len() - 1,
            });
        }
        let mut offsets = Vec::with_capacity(sizes.len() - 1);
        let mut n = 0;
        for w in sizes.windows(2) {
            offsets.push(n);
            n += w[1] * w[0] + w[1];
        }
        Ok(Mlp {
            sizes: sizes.to_vec(),
            activations: activations.to_vec(),
            params: vec![0.0; n],
            offsets,
        })
    }

    /// Number of parameters an architecture with these sizes has.
    pub fn count_params(sizes: &[usize]) -> usize {
        sizes.windows(2).map(|w| w[1] * w[0] + w[1]).sum()
    }

    /// [`Mlp::count_params`], or `None` when the count does not fit a `usize`
    /// (sizes read from a file: a wrapped count could match a short `params`).
    pub fn checked_count_params(sizes: &[usize]) -> Option<usize> {
        sizes.windows(2).try_fold(0usize, |n, w| {
            n.checked_add(w[1].checked_mul(w[0])?.checked_add(w[1])?)
        })
    }

    /// Re-initialises the parameters from `seed`: Glorot-uniform weights
    /// (U(±√(6/(fan_in+fan_out))), the standard choice for tanh), zero biases,
    /// and the last layer's weights scaled by 0.01 so the initial actions are
    /// small.
    pub fn init(&mut self, seed: u64) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n_layers = self.n_layers();
        for l in 0..n_layers {
            let (fan_in, fan_out) = (self.sizes[l], self.sizes[l + 1]);
            let mut limit = (6.0 / (fan_in + fan_out) as f64).sqrt();
            if l + 1 == n_layers {
                limit *= OUTPUT_INIT_SCALE;
            }
            let off = self.offsets[l];
            for w in &mut self.params[off..off + fan_in * fan_out] {
                *w = rng.random_range(-limit..limit);
            }
            for b in &mut self.params[off + fan_in * fan_out..off + fan_in * fan_out + fan_out] {
                *b = 0.0;
            }
        }
    }

    /// Layer sizes, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Per-layer activations.
    pub fn activations(&self) -> &[Activation] {
        &self.activations
    }

    /// Number of layers (weight matrices).
    pub fn n_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Input dimension.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// Output dimension.
    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// Total number of parameters.
    pub fn n_params(&self) -> usize {
        self.params.len()
    }

    /// Widest layer (scratch buffer size).
    pub fn max_width(&self) -> usize {
        self.sizes.iter().copied().max().unwrap_or(0)
    }

    /// The flat parameter vector (layout in the module docs).
    pub fn flat(&self) -> &[f64] {
        &self.params
    }

    /// Mutable access to the flat parameter vector (e.g. for an optimiser step).
    pub fn flat_mut(&mut self) -> &mut [f64] {
        &mut self.params
    }

    /// Copies `p` into the parameters. Panics if the length is wrong; use
    /// [`Mlp::try_set_flat`] for untrusted input.
    pub fn set_flat(&mut self, p: &[f64]) {
        if let Err(e) = self.try_set_flat(p) {
            panic!("Mlp::set_flat: {e}");
        }
    }

    /// Copies `p` into the parameters, or reports a length mismatch.
    pub fn try_set_flat(&mut self, p: &[f64]) -> Result<(), MlpError> {
        if p.len() != self.params.len() {
            return Err(MlpError::WrongLength {
                got: p.len(),
                expected: self.params.len(),
            });
        }
        self.params.copy_from_slice(p);
        Ok(())
    }

    /// Offset of layer `l`'s weight matrix in the flat vector (its bias
    /// starts `sizes[l] * sizes[l + 1]` later).
    pub fn layer_offset(&self, l: usize) -> usize {
        self.offsets[l]
    }

    /// Single-input forward pass using a thread-local scratch buffer: no heap
    /// allocation after the first call on a thread. `x.len()` must be the
    /// input size and `out.len()` the output size (panics otherwise).
    pub fn forward(&self, x: &[f64], out: &mut [f64]) {
        SCRATCH.with(|s| self.forward_with(&mut s.borrow_mut(), x, out));
    }

    /// Single-input forward pass with caller-owned buffers (grown if needed).
    pub fn forward_with(&self, s: &mut Scratch, x: &[f64], out: &mut [f64]) {
        assert_eq!(x.len(), self.input_dim(), "Mlp::forward: input length");
        assert_eq!(out.len(), self.output_dim(), "Mlp::forward: output length");
        let w = self.max_width();
        if s.a.len() < w {
            s.a.resize(w, 0.0);
            s.b.resize(w, 0.0);
        }
        s.a[..x.len()].copy_from_slice(x);
        let n_layers = self.n_layers();
        for l in 0..n_layers {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let off = self.offsets[l];
            let weights = &self.params[off..off + n_in * n_out];
            let bias = &self.params[off + n_in * n_out..off + n_in * n_out + n_out];
            let act = self.activations[l];
            let input = &s.a[..n_in];
            let dst: &mut [f64] = if l + 1 == n_layers {
                out
            } else {
                &mut s.b[..n_out]
            };
            // Four neurons at a time: four independent sums keep the FPU busy where
            // one chain waits on each add's latency. Each sum still runs in input
            // order from its bias, so the result is the same bits.
            let mut rows = weights.chunks_exact(4 * n_in);
            let mut quads = dst.chunks_exact_mut(4);
            let mut o = 0;
            for (w4, d4) in (&mut rows).zip(&mut quads) {
                let (r0, rest) = w4.split_at(n_in);
                let (r1, rest) = rest.split_at(n_in);
                let (r2, r3) = rest.split_at(n_in);
                let mut z = [bias[o], bias[o + 1], bias[o + 2], bias[o + 3]];
                for j in 0..n_in {
                    let xj = input[j];
                    z[0] += r0[j] * xj;
                    z[1] += r1[j] * xj;
                    z[2] += r2[j] * xj;
                    z[3] += r3[j] * xj;
                }
                for (d, z) in d4.iter_mut().zip(z) {
                    *d = act.apply(z);
                }
                o += 4;
            }
            for (d, row) in quads
                .into_remainder()
                .iter_mut()
                .zip(rows.remainder().chunks_exact(n_in))
            {
                let mut z = bias[o];
                for (wi, xi) in row.iter().zip(input) {
                    z += wi * xi;
                }
                *d = act.apply(z);
                o += 1;
            }
            if l + 1 < n_layers {
                std::mem::swap(&mut s.a, &mut s.b);
            }
        }
    }

    /// Batched forward pass of `batch` inputs (`x` is `batch × input_dim`
    /// row-major); keeps every layer's activations in `ws` for
    /// [`Mlp::backward`] and returns the output (`batch × output_dim`).
    pub fn forward_batch<'w>(
        &self,
        ws: &'w mut BatchWorkspace,
        x: &[f64],
        batch: usize,
    ) -> &'w [f64] {
        assert_eq!(
            x.len(),
            batch * self.input_dim(),
            "Mlp::forward_batch: input length"
        );
        ws.batch = batch;
        ws.acts.resize_with(self.sizes.len(), Vec::new);
        for (a, &n) in ws.acts.iter_mut().zip(&self.sizes) {
            a.resize(batch * n, 0.0);
        }
        ws.acts[0].copy_from_slice(x);
        for l in 0..self.n_layers() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let off = self.offsets[l];
            let weights = &self.params[off..off + n_in * n_out];
            let bias = &self.params[off + n_in * n_out..off + n_in * n_out + n_out];
            let (prev, rest) = ws.acts.split_at_mut(l + 1);
            let input = &prev[l];
            let z = &mut rest[0];
            // Bias first, then Z += A · Wᵀ.
            for row in z.chunks_exact_mut(n_out) {
                row.copy_from_slice(bias);
            }
            // SAFETY: the pointers cover batch×n_in, n_out×n_in and batch×n_out
            // elements with the strides given (checked by the resizes above).
            unsafe {
                matrixmultiply::dgemm(
                    batch,
                    n_in,
                    n_out,
                    1.0,
                    input.as_ptr(),
                    n_in as isize,
                    1,
                    weights.as_ptr(),
                    1,
                    n_in as isize,
                    1.0,
                    z.as_mut_ptr(),
                    n_out as isize,
                    1,
                );
            }
            let act = self.activations[l];
            if act != Activation::Linear {
                for v in z.iter_mut() {
                    *v = act.apply(*v);
                }
            }
        }
        ws.output()
    }

    /// Backward pass after [`Mlp::forward_batch`] on the same workspace.
    ///
    /// `dout` is dL/d(output) (`batch × output_dim`). Writes dL/d(params)
    /// summed over the batch into `grad` (overwritten, length
    /// [`Mlp::n_params`]) and, if given, dL/d(input) into `dinput`
    /// (`batch × input_dim`).
    pub fn backward(
        &self,
        ws: &mut BatchWorkspace,
        dout: &[f64],
        grad: &mut [f64],
        dinput: Option<&mut [f64]>,
    ) {
        let batch = ws.batch;
        assert_eq!(
            dout.len(),
            batch * self.output_dim(),
            "Mlp::backward: dout length"
        );
        assert_eq!(grad.len(), self.n_params(), "Mlp::backward: grad length");
        assert_eq!(
            ws.acts.len(),
            self.sizes.len(),
            "Mlp::backward: run forward_batch first"
        );
        let n_layers = self.n_layers();
        ws.delta.clear();
        ws.delta.extend_from_slice(dout);
        for l in (0..n_layers).rev() {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let off = self.offsets[l];
            // dZ = dA ∘ act'(Z), with act' taken from the stored outputs.
            let act = self.activations[l];
            if act != Activation::Linear {
                for (d, &a) in ws.delta.iter_mut().zip(&ws.acts[l + 1]) {
                    *d *= act.derivative_from_output(a);
                }
            }
            let input = &ws.acts[l];
            let (gw, gb) = grad[off..off + n_in * n_out + n_out].split_at_mut(n_in * n_out);
            // dW = dZᵀ · A_prev   (n_out × n_in)
            // SAFETY: dZ is batch×n_out, A_prev batch×n_in, dW n_out×n_in.
            unsafe {
                matrixmultiply::dgemm(
                    n_out,
                    batch,
                    n_in,
                    1.0,
                    ws.delta.as_ptr(),
                    1,
                    n_out as isize,
                    input.as_ptr(),
                    n_in as isize,
                    1,
                    0.0,
                    gw.as_mut_ptr(),
                    n_in as isize,
                    1,
                );
            }
            // db = Σ_batch dZ (in sample order, for determinism).
            gb.fill(0.0);
            for row in ws.delta.chunks_exact(n_out) {
                for (g, d) in gb.iter_mut().zip(row) {
                    *g += d;
                }
            }
            if l == 0 && dinput.is_none() {
                break;
            }
            // dA_prev = dZ · W   (batch × n_in)
            let weights = &self.params[off..off + n_in * n_out];
            ws.delta_prev.resize(batch * n_in, 0.0);
            // SAFETY: dZ is batch×n_out, W n_out×n_in, dA_prev batch×n_in.
            unsafe {
                matrixmultiply::dgemm(
                    batch,
                    n_out,
                    n_in,
                    1.0,
                    ws.delta.as_ptr(),
                    n_out as isize,
                    1,
                    weights.as_ptr(),
                    n_in as isize,
                    1,
                    0.0,
                    ws.delta_prev.as_mut_ptr(),
                    n_in as isize,
                    1,
                );
            }
            std::mem::swap(&mut ws.delta, &mut ws.delta_prev);
        }
        if let Some(dx) = dinput {
            assert_eq!(
                dx.len(),
                batch * self.input_dim(),
                "Mlp::backward: dinput length"
            );
            dx.copy_from_slice(&ws.delta[..batch * self.input_dim()]);
        }
    }
}

#[cfg(test)]
mod tests;
