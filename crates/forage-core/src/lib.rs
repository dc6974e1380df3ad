//! What both sides of forage's learning loop agree on, and nothing else: the
//! [`Env`] trait the environments (forage-env) implement and the learners
//! (forage-learn) drive, with what a step reports. It has no dependencies, so
//! an environment links no optimiser and an optimiser no simulator.

#![warn(missing_docs)]

pub mod env;

pub use env::{Env, EpisodeInfo, Step};
