//! Helpers shared by the training tests.
use forage::train::LogRow;

/// Rows without the wall time, as text (NaN ≠ NaN, but "NaN" = "NaN").
pub fn strip_wall(log: &[LogRow]) -> Vec<String> {
    log.iter()
        .map(|r| {
            format!(
                "{:?}",
                LogRow {
                    wall_seconds: 0.0,
                    ..r.clone()
                }
            )
        })
        .collect()
}
