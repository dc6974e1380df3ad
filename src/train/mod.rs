//! Training: the run folder and its log (`run`), the evolution strategies
//! (`cmaes`: the paper's CMA-ES, sep-CMA-ES, OpenAI-ES, PGPE), PPO (`ppo`, the comparison), independent sessions and shipping the
//! best (`sessions`), training over a distribution of settings (`randomize`)
//! and the scoring of parameter vectors on episodes they all share (`score`).
//!
//! A new trainer is a file here beside `cmaes.rs` and `ppo.rs`: it writes a
//! [`run::RunDir`] with the common [`run::LogRow`] log, scores with
//! [`score::score`] and takes its optimiser from `forage-learn`.
pub mod cmaes;
pub mod ppo;
pub mod randomize;
pub mod run;
pub mod score;
pub mod sessions;
pub mod team;

pub use cmaes::{
    final_pick, train, train_on, EsParams, FinalScore, Strategy, TrainOptions, DEFAULT_ITERATIONS,
    PAPER_SIZES,
};
pub use ppo::{train_ppo, PpoTrainOptions};
pub use randomize::{EnvSource, Randomize};
pub use run::{LogRow, RunDir, GIT_COMMIT};
pub use sessions::{train_sessions, DEFAULT_SESSIONS};
