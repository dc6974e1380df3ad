//! Noise models: the LiDAR beam mixture and multiplicative wheel-speed noise.
//!
//! All randomness comes from the world's seeded streams (see `World::reseed`), drawn
//! in a fixed order, so one seed gives one trajectory. The functions take any
//! generator: the rapier engine draws from [`SimRng`], the fast engine from
//! [`FastRng`] (see `World`).
use crate::config::{ActuatorNoiseConfig, LidarNoiseConfig};
use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};

/// The seeded random stream of the rapier engine's episodes (ChaCha8), and the
/// generator for commands in tests and benches.
pub type SimRng = rand_chacha::ChaCha8Rng;

/// The seeded random stream of the fast engine's episodes: xoshiro256++, about a
/// third of ChaCha8's instructions per draw (the noise is ~600 draws per macro step).
pub type FastRng = rand_xoshiro::Xoshiro256PlusPlus;

/// One standard-normal draw.
#[inline]
pub fn std_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

/// A noisy reading for a beam whose exact distance is `true_range` (m), per the beam
/// mixture: with probability z_hit a Gaussian around the true range (σ = sigma_hit +
/// sigma_hit_rel·range), z_short an exponential short reading in [0, true range],
/// z_max a max-range dropout, z_rand a uniform reading in [0, range_max]. The result
/// is always in [0, range_max].
#[inline]
pub fn lidar_reading<R: Rng + ?Sized>(
    cfg: &LidarNoiseConfig,
    true_range: f64,
    range_max: f64,
    rng: &mut R,
) -> f64 {
    let u: f64 = rng.random();
    let z = if u < cfg.z_hit {
        let sigma = cfg.sigma_hit + cfg.sigma_hit_rel * true_range;
        true_range + sigma * std_normal(rng)
    } else if u < cfg.z_hit + cfg.z_short {
        // Inverse CDF of the exponential truncated to [0, true_range].
        let v: f64 = rng.random();
        let span = 1.0 - (-cfg.lambda_short * true_range).exp();
        -(1.0 - v * span).ln() / cfg.lambda_short
    } else if u < cfg.z_hit + cfg.z_short + cfg.z_max {
        range_max
    } else {
        rng.random::<f64>() * range_max
    };
    z.clamp(0.0, range_max)
}

/// Per-wheel bias factors for one robot and episode: (b_l, b_r), each ~ N(0, std).
pub fn wheel_bias<R: Rng + ?Sized>(cfg: &ActuatorNoiseConfig, rng: &mut R) -> (f64, f64) {
    if !cfg.enabled {
        return (0.0, 0.0);
    }
    (
        cfg.wheel_bias_std * std_normal(rng),
        cfg.wheel_bias_std * std_normal(rng),
    )
}

/// The wheel speeds a robot actually gets this step: command · (1 + bias) · (1 + ε),
/// ε ~ N(0, wheel_noise_std) per wheel. Always draws two normals when enabled, so the
/// stream does not depend on the commands.
#[inline]
pub fn noisy_wheels<R: Rng + ?Sized>(
    cfg: &ActuatorNoiseConfig,
    cmd: (f64, f64),
    bias: (f64, f64),
    rng: &mut R,
) -> (f64, f64) {
    if !cfg.enabled {
        return cmd;
    }
    let el = cfg.wheel_noise_std * std_normal(rng);
    let er = cfg.wheel_noise_std * std_normal(rng);
    (
        cmd.0 * (1.0 + bias.0) * (1.0 + el),
        cmd.1 * (1.0 + bias.1) * (1.0 + er),
    )
}
