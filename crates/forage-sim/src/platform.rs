//! Robot platforms as data: everything about the robot (body, wheels, drive
//! limits, LiDAR beams and range, sensor and actuator noise) in one
//! [`PlatformConfig`], which a scenario can take whole from a file:
//!
//! ```toml
//! [world]
//! platform = "platforms/paper.toml"   # relative to this file's directory
//! ```
//!
//! The platform file holds the tables `[robot]`, `[lidar]` and `[noise]` (the
//! same keys as a scenario's `[world.robot]`, `[world.lidar]` and
//! `[world.noise]`; a key left out takes its default). A scenario names a
//! platform file or writes those tables inline, never both, so what drives the
//! robots is always one place. [`WorldConfig::resolve_platform`] reads the file;
//! every loader (this crate's [`WorldConfig::from_toml_str`] and `forage-env`'s
//! scenario loader) calls it, and after it the config holds the tables inline,
//! so a run folder's stored config stands on its own.
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::config::{ConfigError, LidarConfig, NoiseConfig, RobotConfig, WorldConfig};

/// The tables of a world config that make up a platform, as they appear in a
/// scenario (`[world.robot]`, ...).
const SECTIONS: [&str; 3] = ["robot", "lidar", "noise"];

/// A robot platform: the body and its drive, the range sensor and the noise
/// models. The whole of a platform file; each table must be present.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct PlatformConfig {
    /// Body, wheels and drive limits.
    pub robot: RobotConfig,
    /// The range sensor's beams and range.
    pub lidar: LidarConfig,
    /// Sensor and actuator noise.
    pub noise: NoiseConfig,
}

impl PlatformConfig {
    /// Parse a platform file's text (`[robot]`, `[lidar]`, `[noise]`); errors name
    /// `file_name` and the key. Values are checked against a world by
    /// [`WorldConfig::validate`] (the drive limits depend on its gravity).
    pub fn from_toml_str(text: &str, file_name: &str) -> Result<PlatformConfig, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Toml {
            file: file_name.to_string(),
            message: e.to_string().trim_end().to_string(),
        })
    }

    /// This platform as a platform file's text (round-trips through
    /// [`PlatformConfig::from_toml_str`]).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

impl WorldConfig {
    /// The platform part of this world: its robot, LiDAR and noise.
    pub fn platform_config(&self) -> PlatformConfig {
        PlatformConfig {
            robot: self.robot.clone(),
            lidar: self.lidar.clone(),
            noise: self.noise.clone(),
        }
    }

    /// Replace the robot, LiDAR and noise whole by `p`'s.
    pub fn set_platform(&mut self, p: PlatformConfig) {
        self.robot = p.robot;
        self.lidar = p.lidar;
        self.noise = p.noise;
    }

    /// Load the platform file that `world.platform` names, if any, into this
    /// config and clear the reference. `text` is the scenario's TOML (to find
    /// tables written inline beside the reference, which is an error) and
    /// `origin` its file path: a relative platform path is taken from the
    /// directory of `origin`. Errors start with `origin` and name the field; a
    /// platform file's own errors (unknown or missing keys, out-of-range values)
    /// name that file too, and its keys as written there (`robot.mass`).
    pub fn resolve_platform(&mut self, text: &str, origin: &str) -> Result<(), ConfigError> {
        let Some(rel) = self.platform.take() else {
            return Ok(());
        };
        let named = format!("\"{}\"", rel.display());
        let refused = |allowed: String| ConfigError::Invalid {
            file: Some(origin.to_string()),
            field: "world.platform".to_string(),
            value: named.clone(),
            allowed,
        };
        if let Some(inline) = inline_sections(text).first() {
            return Err(ConfigError::Invalid {
                file: Some(origin.to_string()),
                field: format!("world.{inline}"),
                value: "an inline table".to_string(),
                allowed: format!(
                    "cannot be given beside world.platform = {named}: the platform file \
                     holds [robot], [lidar] and [noise] whole (drop one or the other)"
                ),
            });
        }
        let path: PathBuf = Path::new(origin)
            .parent()
            .unwrap_or(Path::new(""))
            .join(&rel);
        let shown = path.display().to_string();
        let ptext = std::fs::read_to_string(&path).map_err(|e| {
            refused(format!(
                "cannot read the platform file {shown}: {e} (a path relative to the \
                 directory of {origin})"
            ))
        })?;
        // Errors start with the file the user loaded, then name the platform file.
        let where_ = format!("{origin}: platform {shown}");
        self.set_platform(PlatformConfig::from_toml_str(&ptext, &where_)?);
        // Blame the platform file for its own values, in its own keys.
        match self.validate() {
            Err(ConfigError::Invalid {
                field,
                value,
                allowed,
                ..
            }) if SECTIONS
                .iter()
                .any(|s| field.starts_with(&format!("world.{s}"))) =>
            {
                Err(ConfigError::Invalid {
                    file: Some(where_),
                    field: field.trim_start_matches("world.").to_string(),
                    value,
                    allowed,
                })
            }
            // The scenario's own errors are its loader's to report.
            _ => Ok(()),
        }
    }
}

/// The platform tables (`robot`, `lidar`, `noise`) a scenario's TOML writes
/// under `[world]`, in that order (none if the text does not parse: the
/// loader has already reported that).
fn inline_sections(text: &str) -> Vec<&'static str> {
    let Ok(doc) = toml::from_str::<toml::Table>(text) else {
        return Vec::new();
    };
    let Some(world) = doc.get("world").and_then(|w| w.as_table()) else {
        return Vec::new();
    };
    SECTIONS
        .into_iter()
        .filter(|s| world.contains_key(*s))
        .collect()
}
