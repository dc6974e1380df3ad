use super::*;

#[test]
fn tolerant_comparisons() {
    assert!(is_eq(1.0, 1.0 + 5e-7));
    assert!(!is_lt(1.0, 1.0 + 5e-7));
    assert!(is_lt(1.0, 1.0 + 2e-6));
    assert!(is_eq(f64::NAN, f64::NAN));
    assert!(!is_gt(f64::NAN, 0.0));
}

#[test]
fn nan_skipping_min_max() {
    assert_eq!(min(f64::NAN, 0.3), 0.3);
    assert_eq!(max(0.2, f64::NAN), 0.2);
    assert!(TNorm::AlgebraicProduct.compute(f64::NAN, 0.5).is_nan());
    assert_eq!(TNorm::Minimum.compute(f64::NAN, 0.5), 0.5);
}

#[test]
fn norms_and_hedges() {
    assert!((SNorm::AlgebraicSum.compute(0.5, 0.4) - 0.7).abs() < 1e-15);
    assert_eq!(TNorm::BoundedDifference.compute(0.3, 0.4), 0.0);
    assert!((SNorm::BoundedSum.compute(0.7, 0.6) - 1.0).abs() < 1e-15);
    assert_eq!(apply_hedges(&[Hedge::Very, Hedge::Not], 0.25), 0.5625);
    assert!((Hedge::Extremely.apply(0.75) - 0.875).abs() < 1e-15);
    assert!((Hedge::Seldom.apply(0.5) - 0.5).abs() < 1e-15);
}
