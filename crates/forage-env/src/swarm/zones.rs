//! The paper's three LiDAR zones: what the fuzzy controller reads of a scan.
//!
//! The simulator only casts beams; which beams form which zone is controller
//! knowledge, so a new sensor or another zone layout changes this file (and the
//! controller's inputs), not `forage-sim`.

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
