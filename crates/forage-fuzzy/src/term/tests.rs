use super::*;

fn t(kind: TermKind, p: &[f64]) -> Term {
    Term::new("t", kind, p.to_vec(), 1.0)
}

#[test]
fn triangle_and_trapezoid() {
    let tri = t(TermKind::Triangle, &[0.0, 1.0, 3.0]);
    assert_eq!(tri.membership(0.5), 0.5);
    assert_eq!(tri.membership(2.0), 0.5);
    assert_eq!(tri.membership(1.0), 1.0);
    assert_eq!(tri.membership(-1.0), 0.0);
    assert!(tri.membership(f64::NAN).is_nan());
    let tra = t(TermKind::Trapezoid, &[0.0, 1.0, 2.0, 4.0]);
    assert_eq!(tra.membership(0.25), 0.25);
    assert_eq!(tra.membership(1.5), 1.0);
    assert_eq!(tra.membership(3.0), 0.5);
    let shoulder = t(TermKind::Trapezoid, &[1.0, 2.0, 3.0, f64::INFINITY]);
    assert_eq!(shoulder.membership(100.0), 1.0);
}

#[test]
fn ramps_and_curves() {
    let up = t(TermKind::Ramp, &[1.0, 3.0]);
    assert_eq!(up.membership(2.0), 0.5);
    assert_eq!(up.membership(5.0), 1.0);
    let down = t(TermKind::Ramp, &[3.0, 1.0]);
    assert_eq!(down.membership(2.5), 0.25);
    assert_eq!(down.membership(0.0), 1.0);
    let g = t(TermKind::Gaussian, &[0.0, 1.0]);
    assert!((g.membership(1.0) - (-0.5f64).exp()).abs() < 1e-15);
    let b = t(TermKind::Bell, &[0.0, 2.0, 1.0]);
    assert_eq!(b.membership(2.0), 0.5);
    let s = t(TermKind::Sigmoid, &[1.0, 4.0]);
    assert_eq!(s.membership(1.0), 0.5);
    let ss = t(TermKind::SShape, &[0.0, 2.0]);
    assert_eq!(ss.membership(1.0), 0.5);
    assert_eq!(ss.membership(0.5), 0.125);
    let z = t(TermKind::ZShape, &[0.0, 2.0]);
    assert_eq!(z.membership(1.5), 0.125);
    let pi = t(TermKind::PiShape, &[0.0, 1.0, 2.0, 3.0]);
    assert_eq!(pi.membership(1.5), 1.0);
    let r = Term::new("r", TermKind::Rectangle, vec![1.0, 2.0], 0.5);
    assert_eq!(r.membership(1.5), 0.5);
    assert_eq!(r.membership(2.5), 0.0);
}

#[test]
fn linear_is_dot_product_plus_constant() {
    let l = t(TermKind::Linear, &[2.0, -1.0, 0.5]);
    assert_eq!(l.linear_value(&[3.0, 4.0]), 2.5);
    let c = t(TermKind::Constant, &[0.7]);
    assert_eq!(c.linear_value(&[1.0]), 0.7);
}
