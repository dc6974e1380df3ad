//! The shipped scenario presets beyond the paper's setting, compiled in so
//! benches, tests and the Python package reach them without the repository's
//! `configs/` folder: `configs/scale/robots-N.toml`, swarms of 20, 50 and 100
//! robots in worlds sized for them (the rule: docs/SCALE.md).
use crate::config::Config;
use crate::error::EnvError;

/// Swarm size, file name under `configs/`, and text of each scale preset.
pub const SCALE: [(usize, &str, &str); 3] = [
    (
        20,
        "scale/robots-20.toml",
        include_str!("../../../configs/scale/robots-20.toml"),
    ),
    (
        50,
        "scale/robots-50.toml",
        include_str!("../../../configs/scale/robots-50.toml"),
    ),
    (
        100,
        "scale/robots-100.toml",
        include_str!("../../../configs/scale/robots-100.toml"),
    ),
];

/// The scale preset for `robots` robots (one of [`SCALE`]'s sizes).
pub fn scale(robots: usize) -> Result<Config, EnvError> {
    let Some((_, name, text)) = SCALE.iter().find(|p| p.0 == robots) else {
        let sizes: Vec<String> = SCALE.iter().map(|p| p.0.to_string()).collect();
        return Err(EnvError::Invalid(format!(
            "no scale preset for {robots} robots: expected one of {}",
            sizes.join(", ")
        )));
    };
    Config::from_toml_str(text, &format!("configs/{name}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every preset parses, holds its swarm, and follows the sizing rule its
    /// header states, so a hand edit that breaks the rule fails here.
    #[test]
    fn presets_follow_their_rule() {
        for (n, _, _) in SCALE {
            let c = scale(n).unwrap();
            assert_eq!(c.swarm.robots, n);
            let k = (n as f64 / 3.0).sqrt();
            let side = (2.5 * n as f64).sqrt();
            assert!((c.world.arena.width - side).abs() < 0.6, "{n}: arena");
            assert_eq!(c.world.arena.width, c.world.arena.height);
            assert!((c.task.nest.radius - 0.4 * k).abs() < 0.05, "{n}: nest");
            assert!((c.world.boxes.size - 0.2 * k).abs() < 0.02, "{n}: box");
            let mass = c.world.boxes.size / 0.2;
            assert!((c.world.boxes.mass - mass).abs() < 1e-9, "{n}: mass");
            // One robot's traction cannot move it.
            let need = c.world.boxes.floor_friction * c.world.boxes.mass * c.world.physics.gravity;
            assert!(
                need > c.world.robot.max_drive_force,
                "{n}: one robot moves it"
            );
            let steps = (7.0 * c.world.arena.width / 5.0).round() * 100.0;
            assert_eq!(c.task.max_steps as f64, steps, "{n}: steps");
            let margin = 0.6 + c.world.boxes.size / 2.0;
            assert!(
                (c.task.wall_margin - margin).abs() < 1e-3,
                "{n}: wall margin"
            );
        }
        assert!(scale(7).unwrap_err().to_string().contains("20, 50, 100"));
    }
}
