//! forage's physical world: a walled arena, differential-drive robots, pushable
//! square boxes, a nest zone and a 13-beam LiDAR with noise, on rapier2d.
//!
//! Conventions: SI units, f64 in the API (rapier's f32 inside), origin at the arena
//! centre, x right, y up, angles counter-clockwise radians, heading 0 = +x.
//!
//! - [`config`]: [`WorldConfig`], every physical parameter with the paper's defaults,
//!   TOML loading and validation.
//! - [`world`]: [`World`], the bodies, the step (wheel forces, floor friction) and
//!   the ray casts; `Clone` is the episode reset.
//! - [`drive`]: commands → wheel speeds → bounded wheel forces.
//! - [`lidar`]: beam directions and [`zones`].
//! - [`noise`]: the LiDAR beam mixture and wheel-speed noise.
//! - [`snapshot`]: a plain copy of the world for pictures.
//!
//! Determinism: all randomness comes from one ChaCha8 stream set by
//! [`World::reseed`]; same config, same seed, same commands → bit-identical states.
pub mod config;
pub mod drive;
pub mod lidar;
pub mod noise;
pub mod snapshot;
pub mod world;

pub use config::{
    ActuatorNoiseConfig, ArenaConfig, BoxConfig, ConfigError, LidarConfig, LidarNoiseConfig,
    NestConfig, NoiseConfig, PhysicsConfig, RobotConfig, WorldConfig, N_BEAMS,
    PAPER_LIDAR_ANGLES_DEG,
};
pub use lidar::{zones, Zones};
pub use snapshot::{BoxShot, RobotShot, Snapshot};
pub use world::{BoxId, Pose, RobotId, World};
