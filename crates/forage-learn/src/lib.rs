//! Learning for forage: an ask/tell CMA-ES (full covariance with a lazy
//! eigendecomposition, or separable), PPO, and the environment interface
//! they drive. It knows nothing of foraging: the root crate implements
//! [`Env`] for its task and runs its own episodes.
//!
//! Layout, one concern a file:
//! - [`cmaes`]: options, strategy parameters and ask/tell (`cmaes/mod.rs`),
//!   the binary checkpoint format (`cmaes/checkpoint.rs`).
//! - [`ppo`]: configuration, learner and rollouts (`ppo/mod.rs`), the loss
//!   and its gradient (`ppo/loss.rs`), the checkpointable [`ppo::PpoState`]
//!   (`ppo/state.rs`).
//! - [`env`](mod@env): the [`Env`] trait and what a step reports.
//! - [`bench`](mod@bench): timings of CMA-ES generations and checkpoints.
//! - [`toy`]: a tiny task for tests.
//!
//! Unit tests sit beside the code, in `tests.rs` files for the two large
//! modules; `rollout.rs` is test-only support (a deterministic parallel
//! episode runner).

#![warn(missing_docs)]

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
