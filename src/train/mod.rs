//! Training: the run folder and its log (`run`), the evolution strategies
//! (`cmaes`: the paper's CMA-ES, sep-CMA-ES, OpenAI-ES, PGPE), PPO (`ppo`, the comparison), independent sessions and shipping the
//! best (`sessions`), training over a distribution of settings (`randomize`)
//! and the scoring of parameter vectors on episodes they all share (`score`).
//!
//! A new trainer is a file here beside `cmaes.rs` and `ppo.rs`: it writes a
//! [`run::RunDir`] with the common [`run::LogRow`] log, scores with
//! [`score::score`] and takes its optimiser from `forage-learn`.
/// The engine `forage train` trains on unless told otherwise: the fast
/// engine, about 6× rapier's speed, is what makes a 12 M-step run fit in
/// 5 minutes; every policy it ships is evaluated on rapier (the reference).
pub const TRAIN_ENGINE: forage_sim::PhysicsEngine = forage_sim::PhysicsEngine::Fast;

pub mod cmaes;
pub mod ppo;
pub mod randomize;
pub mod run;
pub mod score;
pub mod sessions;
pub mod team;

pub use cmaes::{
    final_pick, train, train_on, EsParams, FinalScore, Strategy, TrainOptions, DEFAULT_BUDGET,
    DEFAULT_ITERATIONS, PAPER_SIZES, UNLIMITED_ITERATIONS,
};
pub use ppo::{train_ppo, PpoTrainOptions};
pub use randomize::{EnvSource, Randomize};
pub use run::{LogRow, RunDir, TrainMeter, GIT_COMMIT};
pub use sessions::{train_sessions, PAPER_SESSIONS};
