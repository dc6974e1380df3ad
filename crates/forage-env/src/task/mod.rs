//! The foraging MDP (paper §2.3): reset, observation, action, reward, done.
//!
//! Like a VMAS scenario, the task is one file with a handful of methods; the
//! simulator knows nothing of it. This is the only place the paper's reward lives.
pub mod foraging;
pub mod potential;

pub use foraging::{
    Behaviour, EpisodeStats, Foraging, Progress, RewardCase, RewardInputs, RotationObs, TaskConfig,
};
