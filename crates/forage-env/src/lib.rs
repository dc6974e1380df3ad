//! The foraging environment as a library, with no command-line, progress-bar
//! or plotting dependencies: what the `forage` binary, the Python bindings and
//! a user's own program build on.
//!
//! - [`swarm`]: microscopic fuzzy controllers bound to robots, and the U
//!   formation whose slots they chase (the seam for a new sensor).
//! - [`scenario`]: the [`Scenario`] trait (make / reset / observe / reward /
//!   done / info) any task implements.
//! - [`observation`]: the observation as a table of named terms.
//! - [`task`]: the foraging scenario (the only place the reward and the nest
//!   live), with its term table and scripted driver.
//! - [`config`]: the scenario TOML (`[world]`, `[swarm]`, `[task]`); [`presets`]:
//!   the shipped ones beyond the paper's (swarms of 20–100).
//! - [`driver`]: what moves the formation each macro step (learned, scripted).
//! - [`episode`]: the one episode runner, its seeds, traces and summaries.
//! - [`setting`]: the settings experiments vary (robots, box size and mass, ...),
//!   one parser and one checked setter.
/// The [`Env`](learn::Env) trait the foraging task implements, under the path
/// its users know (`forage_env::learn::{Env, Step}`); it lives in forage-core so
/// this crate links no optimiser (faer).
pub use forage_core::env as learn;
pub use forage_fuzzy as fuzzy;
pub use forage_policy as policy;
pub use forage_sim as sim;

pub mod config;
pub mod csv_fields;
pub mod driver;
pub mod episode;
pub mod error;
pub mod observation;
pub mod presets;
pub mod scenario;
pub mod setting;
pub mod swarm;
pub mod task;

pub use error::EnvError;
pub use scenario::{Done, Recorder, Scenario};
pub use setting::{Overrides, Setting};
