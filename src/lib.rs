//! forage: a swarm of simulated differential-drive robots learns to push a box home.
//!
//! The physical world, the fuzzy engine, the policy network and the optimisers are
//! their own crates (re-exported here); this crate binds them into the foraging
//! system: training (`train`), experiments named for their commands (`sweep`,
//! `paper`, `compare`, `study`, `stress`, `sim_demo`), pictures (`render`) and measurements
//! (`bench`); the controllers, the formation and the MDP (`swarm`, `task`) are
//! forage-env's, re-exported. `cli` is the command line, which nothing else uses.
pub use forage_fuzzy as fuzzy;
pub use forage_learn as learn;
pub use forage_policy as policy;
pub use forage_sim as sim;

pub use forage_env::{config, driver, episode, setting, swarm, task};

pub mod bench;
pub mod beyond;
pub mod cli;
pub mod compare;
pub mod files;
pub mod paper;
pub mod progress;
pub mod render;
pub mod sim_demo;
pub mod stress;
pub mod study;
pub mod sweep;
pub mod train;
