//! The foraging scenario (paper §2.3): reset, observation, action, reward, done.
//!
//! Like a VMAS scenario, the task is one file (`foraging.rs`, a
//! [`crate::Scenario`]) with its config, observation terms and scripted driver
//! beside it; the simulator knows nothing of it. This is the only place the
//! paper's reward and the nest live.
pub mod foraging;
pub mod potential;

pub use foraging::{
    Behaviour, EpisodeStats, Foraging, NestConfig, Progress, RewardCase, RewardInputs, RotationObs,
    TaskConfig,
};
