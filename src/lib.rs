//! forage: a swarm of simulated differential-drive robots learns to push a box home.
pub use forage_fuzzy as fuzzy;
pub use forage_learn as learn;
pub use forage_policy as policy;
pub use forage_sim as sim;
