//! LiDAR geometry: beam directions. What a controller makes of a scan (the
//! paper's three zones) is controller knowledge and lives in `forage-env`'s `swarm`.
use crate::config::LidarConfig;

/// Beam directions relative to the heading, counter-clockwise radians: beam i points
/// at −(paper angle i), so the paper's −105° (beam 0) is +105° CCW, the robot's left.
pub fn beam_offsets(cfg: &LidarConfig) -> Vec<f64> {
    cfg.angles_deg.iter().map(|d| (-d).to_radians()).collect()
}
