//! The policy network: a small fully connected MLP over `f64` whose parameters
//! live in one flat vector (what CMA-ES evolves), with an allocation-free
//! single-input forward pass and a batched forward/backward pass (for PPO),
//! plus the JSON policy file format and its exports (ONNX, safetensors).

mod file;
mod mlp;
pub mod onnx;
mod tensors;

pub use file::{
    remove_stale_temporaries, write_atomic, Architecture, ObsNorm, PolicyError, PolicyFile,
    OBSERVATION_KEY, POLICY_FORMAT, POLICY_VERSION,
};
pub use mlp::{Activation, BatchWorkspace, Mlp, MlpError, PackedMlp, Scratch, DEFAULT_SIZES};
pub use onnx::{ONNX_INPUT, ONNX_IR_VERSION, ONNX_OPSET, ONNX_OUTPUT};
pub use tensors::LayerParams;
