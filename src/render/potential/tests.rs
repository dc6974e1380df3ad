use super::*;
use crate::render::scene::tests::{decode_png, distinct_colours, look};

// The paper-literal reading (attractor behind the box), as the reward computes it.
fn attractive_point(box_xy: Vec2, goal: Vec2, offset: f64) -> Vec2 {
    potential::attractor(box_xy, goal, offset)
}

fn potential(x: f64, y: f64, box_xy: Vec2, goal: Vec2, offset: f64) -> Vec2 {
    potential::field((x, y), box_xy, goal, offset)
}

fn magnitude_beta(x: f64, y: f64, box_xy: Vec2, goal: Vec2, offset: f64, beta: f64) -> f64 {
    potential::magnitude_beta((x, y), box_xy, goal, offset, beta)
}

const B: Vec2 = (1.0, 0.5);
const G: Vec2 = (-2.0, -1.0);
const OFF: f64 = 0.2;

fn mag(x: f64, y: f64) -> f64 {
    let (ux, uy) = potential(x, y, B, G, OFF);
    ux.hypot(uy)
}

#[test]
fn attractive_charge_is_behind_the_box() {
    let a = attractive_point(B, G, OFF);
    // Distance OFF from the box, on the far side from the goal.
    assert!(((a.0 - B.0).hypot(a.1 - B.1) - OFF).abs() < 1e-12);
    let da = (a.0 - G.0).hypot(a.1 - G.1);
    let db = (B.0 - G.0).hypot(B.1 - G.1);
    assert!((da - db - OFF).abs() < 1e-12);
}

#[test]
fn magnitude_bounded_and_maximal_between_the_charges() {
    let a = attractive_point(B, G, OFF);
    // Between the charges the two unit vectors point the same way: |U| = 2.
    for t in [0.1, 0.5, 0.9] {
        let p = (B.0 + t * (a.0 - B.0), B.1 + t * (a.1 - B.1));
        assert!((mag(p.0, p.1) - 2.0).abs() < 1e-9, "t = {t}");
        assert!((magnitude_beta(p.0, p.1, B, G, OFF, 60.0) - 1.0).abs() < 1e-9);
    }
    // On the box–goal line beyond either charge the vectors cancel.
    let d = unit((a.0 - B.0, a.1 - B.1));
    for s in [0.05, 0.5, 3.0] {
        assert!(mag(a.0 + s * d.0, a.1 + s * d.1) < 1e-9);
        assert!(mag(B.0 - s * d.0, B.1 - s * d.1) < 1e-9);
    }
    // Bounded everywhere; the charges themselves give finite values.
    let mut max = 0.0f64;
    for i in -40..=40 {
        for j in -40..=40 {
            let m = mag(B.0 + 0.02 * i as f64, B.1 + 0.02 * j as f64);
            assert!(m.is_finite() && m <= 2.0 + 1e-12);
            max = max.max(m);
        }
    }
    assert!(max > 1.9);
    assert!(mag(a.0, a.1).is_finite() && mag(B.0, B.1).is_finite());
}

#[test]
fn magnitude_matches_the_subtended_angle_and_fades_far_away() {
    // |U| = 2 sin(φ/2) with φ the angle a–x–b.
    let a = attractive_point(B, G, OFF);
    for &(x, y) in &[(1.3, 0.9), (0.7, 0.2), (1.05, 0.62), (2.0, -0.4)] {
        let u = unit((a.0 - x, a.1 - y));
        let v = unit((B.0 - x, B.1 - y));
        let phi = (u.0 * v.0 + u.1 * v.1).clamp(-1.0, 1.0).acos();
        assert!((mag(x, y) - 2.0 * (phi / 2.0).sin()).abs() < 1e-9);
    }
    assert!(mag(B.0 + 50.0, B.1 + 80.0) < 0.01);
    assert!(magnitude_beta(B.0 + 0.5, B.1 - 0.3, B, G, OFF, 60.0) < 1e-6);
}

#[test]
fn symmetric_about_the_box_goal_line() {
    let d = unit((B.0 - G.0, B.1 - G.1));
    let n = (-d.1, d.0);
    for &(s, t) in &[(0.1, 0.05), (0.3, 0.2), (-0.4, 0.7), (0.15, 0.01)] {
        let p = (B.0 + s * d.0 + t * n.0, B.1 + s * d.1 + t * n.1);
        let q = (B.0 + s * d.0 - t * n.0, B.1 + s * d.1 - t * n.1);
        assert!((mag(p.0, p.1) - mag(q.0, q.1)).abs() < 1e-12);
        // The field itself mirrors: its component along the line is equal, across it opposite.
        let (up, uq) = (
            potential(p.0, p.1, B, G, OFF),
            potential(q.0, q.1, B, G, OFF),
        );
        let along = |u: Vec2| u.0 * d.0 + u.1 * d.1;
        let across = |u: Vec2| u.0 * n.0 + u.1 * n.1;
        assert!((along(up) - along(uq)).abs() < 1e-12);
        assert!((across(up) + across(uq)).abs() < 1e-12);
    }
}

#[test]
fn threshold_region_is_the_thin_lens() {
    // (|U|/2)^60 > 0.2 ⇔ the segment is seen under more than 2·asin(0.2^(1/60)).
    let phi_min = 2.0 * 0.2f64.powf(1.0 / 60.0).asin();
    assert!((phi_min.to_degrees() - 153.6).abs() < 0.1);
    let a = attractive_point(B, G, OFF);
    let mid = ((a.0 + B.0) / 2.0, (a.1 + B.1) / 2.0);
    let d = unit((a.0 - B.0, a.1 - B.1));
    let n = (-d.1, d.0);
    // Lens half-width at the middle: (OFF/2)·tan((π − φ)/2).
    let half = OFF / 2.0 * ((std::f64::consts::PI - phi_min) / 2.0).tan();
    let at = |t: f64| magnitude_beta(mid.0 + t * n.0, mid.1 + t * n.1, B, G, OFF, 60.0);
    assert!(at(0.9 * half) > 0.2);
    assert!(at(1.1 * half) < 0.2);
    assert!(magnitude_beta(B.0, B.1, B, G, OFF, 60.0) <= 1.0);
}

#[test]
fn box_at_goal_gives_no_field() {
    assert_eq!(potential(0.3, 0.2, G, G, OFF), (0.0, 0.0));
}

#[test]
fn figure_png_is_valid() {
    let fig = PotentialFigure::default();
    let img = render_potential(&fig, 300).unwrap();
    let bytes = img.encode_png().unwrap();
    look("potential.png", &bytes);
    let (w, h, data, ch) = decode_png(&bytes);
    assert_eq!((w, h), (900, 337));
    assert!(distinct_colours(&data, ch) > 30);
    // Panel (d) holds both threshold colours.
    let yellow = viridis(1.0);
    assert!(data.chunks_exact(ch).any(|p| p[..3] == yellow));
    let bad = PotentialFigure {
        epsilon: 1.5,
        ..fig
    };
    assert!(render_potential(&bad, 300).is_err());
}
