use super::*;
use crate::render::scene::tests::{decode_png, distinct_colours, look};

#[test]
fn slots_follow_the_paper_geometry() {
    let (alpha, n) = (1.0, 12);
    let s = u_slots(0.5, -0.2, 0.3, 0.8, alpha, n);
    let beta = (TAU - alpha) / n as f64;
    for w in s.windows(2) {
        // Chord between neighbours ↔ angle β on the circle.
        let chord = (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1);
        assert!((chord - 2.0 * 0.8 * (beta / 2.0).sin()).abs() < 1e-12);
    }
    // Symmetric about the heading: the mean of the slots lies opposite the opening.
    let (mx, my) = s.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let back = (my / n as f64 + 0.2).atan2(mx / n as f64 - 0.5);
    assert!(((back - 0.3).rem_euclid(TAU) - PI).abs() < 1e-9);
}

#[test]
fn diagram_png() {
    let alpha = 60f64.to_radians();
    let d = FormationDiagram {
        slots: u_slots(0.0, 0.0, PI / 2.0, 1.0, alpha, 12),
        x: 0.0,
        y: 0.0,
        theta: PI / 2.0,
        radius: 1.0,
        alpha,
        robot_radius: 0.1,
        size_px: 500,
    };
    let bytes = render_formation(&d).unwrap().encode_png().unwrap();
    look("formation.png", &bytes);
    let (w, h, data, ch) = decode_png(&bytes);
    assert_eq!((w, h), (500, 500));
    assert!(distinct_colours(&data, ch) > 20);
    assert!(
        data.chunks_exact(ch)
            .filter(|p| p[..3] == [214, 39, 40])
            .count()
            > 500
    );
    let bad = FormationDiagram {
        alpha: 7.0,
        ..d.clone()
    };
    assert!(render_formation(&bad).is_err());
    // Works for a single robot too.
    let one = FormationDiagram {
        slots: u_slots(0.0, 0.0, 0.0, 1.0, alpha, 1),
        ..d
    };
    assert!(render_formation(&one).is_ok());
}
