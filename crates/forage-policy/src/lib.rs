//! The policy network: a small fully connected MLP over `f64` whose parameters
//! live in one flat vector (what CMA-ES evolves), with an allocation-free
//! single-input forward pass and a batched forward/backward pass (for PPO),
//! plus the JSON policy file format.

mod file;
mod mlp;

pub use file::{
    write_atomic, Architecture, ObsNorm, PolicyError, PolicyFile, POLICY_FORMAT, POLICY_VERSION,
};
pub use mlp::{Activation, BatchWorkspace, Mlp, MlpError, Scratch, DEFAULT_SIZES};
