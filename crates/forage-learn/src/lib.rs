//! Learning for forage: evolution strategies on one ask/tell interface
//! ([`AskTell`]: CMA-ES with a full covariance and a lazy eigendecomposition
//! or a separable one, OpenAI-ES, PGPE with ClipUp, SNES), PPO, and the
//! environment interface they drive. It knows nothing of foraging: the root crate implements
//! [`Env`] for its task and runs its own episodes.
//!
//! Layout, one concern a file:
//! - [`cmaes`]: options, strategy parameters and ask/tell (`cmaes/mod.rs`),
//!   the binary checkpoint format (`cmaes/checkpoint.rs`).
//! - [`openai_es`]: OpenAI-ES (Salimans et al. 2017), one file.
//! - [`pgpe`]: PGPE with ClipUp (Toklu et al. 2020), one file.
//! - [`snes`]: SNES (Schaul et al. 2011, Wierstra et al. 2014), one file.
//! - [`strategy`]: what the strategies share: [`AskTell`], centred ranks,
//!   seeded noise, Adam.
//! - [`state`]: the one serde path of the JSON strategies' state files.
//! - [`search`]: [`Search`], any strategy behind one object-safe interface
//!   that saves itself into a run folder.
//! - [`registry`]: the one list of training algorithms every command reads.
//! - [`ppo`]: configuration, learner and rollouts (`ppo/mod.rs`), the loss
//!   and its gradient (`ppo/loss.rs`), the checkpointable [`ppo::PpoState`]
//!   (`ppo/state.rs`).
//! - [`env`](mod@env): the [`Env`] trait and what a step reports (from forage-core).
//! - [`bench`](mod@bench): timings of the strategies' generations and CMA-ES checkpoints.
//! - [`toy`]: a tiny task for tests.
//!
//! Unit tests sit beside the code, in `tests.rs` files for the two large
//! modules; `rollout.rs` is test-only support (a deterministic parallel
//! episode runner).

#![warn(missing_docs)]

pub mod bench;
pub mod bits;
pub mod cmaes;
/// The environment interface, from forage-core (so forage-env can implement it
/// without linking the optimisers); `forage_learn::env` keeps its old path.
pub use forage_core::env;
pub mod openai_es;
pub mod pgpe;
pub mod ppo;
pub mod registry;
#[cfg(test)]
mod rollout;
pub mod search;
pub mod snes;
pub mod state;
pub mod strategy;
#[cfg(test)]
mod strategy_tests;
#[cfg(test)]
mod test_util;
pub mod toy;

pub use bench::{
    bench_ask_tell, bench_checkpoint, bench_generation, CheckpointBench, GenerationBench,
};
pub use cmaes::{CmaError, CmaEs, CmaMode, CmaOptions};
pub use env::{Env, EpisodeInfo, Step};
pub use openai_es::{OpenAiEs, OpenAiEsOptions, OpenAiEsParams};
pub use pgpe::{Pgpe, PgpeOptions, PgpeParams};
pub use ppo::{Ppo, PpoConfig, PpoError, UpdateStats};
pub use registry::{Algorithm, Params, ALGORITHMS};
pub use search::Search;
pub use snes::{Snes, SnesOptions, SnesParams};
pub use strategy::{AskTell, EsError};
