//! forage's physical world (in progress; see docs/API_CONTRACT.md).
pub mod snapshot;
pub use snapshot::{BoxShot, RobotShot, Snapshot};
