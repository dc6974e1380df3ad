//! Shared helpers for the integration tests.
#![allow(dead_code)]
use forage_sim::{PhysicsEngine, WorldConfig};

/// The paper's world with both noise models off, on the rapier engine.
pub fn quiet() -> WorldConfig {
    quiet_on(PhysicsEngine::Rapier)
}

/// The paper's world with both noise models off, on engine `e`.
pub fn quiet_on(e: PhysicsEngine) -> WorldConfig {
    let mut c = on(e);
    c.noise.lidar.enabled = false;
    c.noise.actuator.enabled = false;
    c
}

/// The paper's world (noise on) on engine `e`.
pub fn on(e: PhysicsEngine) -> WorldConfig {
    let mut c = WorldConfig::default();
    c.physics.engine = e;
    c
}

/// Runs each named test function `f(engine)` once per engine, as the tests
/// `rapier::f` and `fast::f`: the model's checks hold on both.
#[macro_export]
macro_rules! on_both_engines {
    ($($name:ident),* $(,)?) => {
        mod rapier {
            $( #[test] fn $name() { super::$name(forage_sim::PhysicsEngine::Rapier) } )*
        }
        mod fast {
            $( #[test] fn $name() { super::$name(forage_sim::PhysicsEngine::Fast) } )*
        }
    };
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
