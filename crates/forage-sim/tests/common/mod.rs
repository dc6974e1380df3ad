//! Shared helpers for the integration tests.
#![allow(dead_code)]
use forage_sim::WorldConfig;

/// The paper's world with both noise models off.
pub fn quiet() -> WorldConfig {
    let mut c = WorldConfig::default();
    c.noise.lidar.enabled = false;
    c.noise.actuator.enabled = false;
    c
}

/// Angle difference wrapped to (−π, π].
pub fn ang_diff(a: f64, b: f64) -> f64 {
    let mut d = (a - b) % std::f64::consts::TAU;
    if d > std::f64::consts::PI {
        d -= std::f64::consts::TAU;
    }
    if d <= -std::f64::consts::PI {
        d += std::f64::consts::TAU;
    }
    d
}
