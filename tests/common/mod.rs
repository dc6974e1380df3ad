//! Helpers shared by the training tests.
use forage::config::Config;
use forage::train::{LogRow, TrainOptions};

/// A run small enough for a test: 12-step episodes, two per candidate, a
/// 5-unit hidden layer, validation every other iteration, two finalists of
/// three episodes each; the rest from `base`, which each test then overrides.
pub fn tiny_options(base: TrainOptions) -> (Config, TrainOptions) {
    let mut c = Config::default();
    c.task.max_steps = 12;
    let o = TrainOptions {
        episodes: 2,
        hidden: vec![5],
        validate_every: 2,
        validate_episodes: 2,
        finalists: 2,
        final_episodes: 3,
        ..base
    };
    (c, o)
}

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
