//! LiDAR geometry: beam directions and the three zones the fuzzy controller reads.
use crate::config::LidarConfig;

/// The nearest reading in each of the paper's three zones (m).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Zones {
    /// Beams 0–3 (the robot's left).
    pub left: f64,
    /// Beams 4–8 (ahead).
    pub front: f64,
    /// Beams 9–12 (the robot's right).
    pub right: f64,
}

/// Zone values of a 13-beam scan: left = min of beams 0–3, front = 4–8, right = 9–12.
/// A shorter scan uses what it has (a missing zone reads +∞); NaN readings are skipped.
pub fn zones(scan: &[f64]) -> Zones {
    let min_of = |lo: usize, hi: usize| {
        scan.iter()
            .take(hi + 1)
            .skip(lo)
            .copied()
            .filter(|v| !v.is_nan())
            .fold(f64::INFINITY, f64::min)
    };
    Zones {
        left: min_of(0, 3),
        front: min_of(4, 8),
        right: min_of(9, 12),
    }
}

/// Beam directions relative to the heading, counter-clockwise radians: beam i points
/// at −(paper angle i), so the paper's −105° (beam 0) is +105° CCW, the robot's left.
pub fn beam_offsets(cfg: &LidarConfig) -> Vec<f64> {
    cfg.angles_deg.iter().map(|d| (-d).to_radians()).collect()
}
