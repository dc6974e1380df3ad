//! Learning for forage: an ask/tell CMA-ES (full covariance with a lazy
//! eigendecomposition, or separable), the environment interface, a parallel
//! and thread-count-independent episode runner, and PPO.

pub mod bench;
pub mod cmaes;
pub mod env;
pub mod ppo;
#[cfg(test)]
mod rollout;
pub mod toy;

pub use bench::{bench_checkpoint, bench_generation, CheckpointBench, GenerationBench};
pub use cmaes::{CmaError, CmaEs, CmaMode, CmaOptions};
pub use env::{Env, EpisodeInfo, Step};
pub use ppo::{Ppo, PpoConfig, PpoError, UpdateStats};
