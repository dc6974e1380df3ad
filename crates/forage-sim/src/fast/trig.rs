//! `sin_cos` for the fast engine: fdlibm's polynomial kernels after a two-part
//! reduction by π/2, within about 1 ulp of the library's for the angles an episode
//! produces (headings and half-step headings, |x| < 10).
//!
//! *Why:* glibc's `sincos` costs ~200 instructions and the fast engine took ~190
//! a macro step (the drive's mid-step heading, squares' orientation, scans), 8 % of
//! an episode; this is ~40. Arguments beyond ±1e5 or not finite go to the library.
// fdlibm's constants as it prints them (they round to the intended doubles).
#![allow(clippy::excessive_precision)]

/// π/2 in two parts: the first has 33 significant bits, so k·`PIO2_HI` is exact for
/// |k| < 2²⁰ (fdlibm's `pio2_1`, `pio2_1t`).
const PIO2_HI: f64 = 1.570_796_326_734_125_614_17;
const PIO2_LO: f64 = 6.077_100_506_506_192_249_32e-11;

/// sin on [−π/4, π/4] (fdlibm `__kernel_sin`).
#[inline(always)]
fn kernel_sin(x: f64) -> f64 {
    const S1: f64 = -1.666_666_666_666_663_243_48e-1;
    const S2: f64 = 8.333_333_333_322_489_461_24e-3;
    const S3: f64 = -1.984_126_982_985_794_931_34e-4;
    const S4: f64 = 2.755_731_370_707_006_767_89e-6;
    const S5: f64 = -2.505_076_025_340_686_341_95e-8;
    const S6: f64 = 1.589_690_995_211_550_102_21e-10;
    let z = x * x;
    let r = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
    x + x * z * (S1 + z * r)
}

/// cos on [−π/4, π/4] (fdlibm `__kernel_cos`, with its correction of 1 − z/2).
#[inline(always)]
fn kernel_cos(x: f64) -> f64 {
    const C1: f64 = 4.166_666_666_666_660_190_37e-2;
    const C2: f64 = -1.388_888_888_887_410_957_49e-3;
    const C3: f64 = 2.480_158_728_947_672_941_78e-5;
    const C4: f64 = -2.755_731_435_139_066_330_35e-7;
    const C5: f64 = 2.087_572_321_298_174_827_90e-9;
    const C6: f64 = -1.135_964_755_778_819_482_65e-11;
    let z = x * x;
    let r = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + z * r)
}

/// (sin x, cos x).
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 1e5 || x.is_nan() {
        return x.sin_cos();
    }
    // Round to the nearest integer by adding and subtracting 1.5·2⁵²: two adds,
    // where `round` is a library call without SSE4.1 (ties go to even: either
    // quadrant is right at ±π/4).
    const SHIFTER: f64 = 6_755_399_441_055_744.0;
    let k = (x * std::f64::consts::FRAC_2_PI + SHIFTER) - SHIFTER;
    let r = (x - k * PIO2_HI) - k * PIO2_LO;
    let (s, c) = (kernel_sin(r), kernel_cos(r));
    match (k as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::sin_cos;
    use rand::{RngExt, SeedableRng};

    #[test]
    fn matches_the_library_within_two_ulps_of_one() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let mut worst = 0.0f64;
        let edges = [
            0.0,
            -0.0,
            1e-300,
            std::f64::consts::FRAC_PI_4,
            std::f64::consts::PI,
        ];
        let samples = (0..200_000)
            .map(|i| {
                let span = if i % 2 == 0 { 4.0 } else { 1e4 };
                rng.random_range(-span..span)
            })
            .chain(edges.iter().flat_map(|&e| [e, -e]));
        for x in samples {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        }
        assert!(worst <= 2.0 * f64::EPSILON, "worst error {worst:e}");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(1e6), 1e6f64.sin_cos());
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
