use super::*;

#[test]
fn hand_computed_values() {
    // Box at (1, 0), goal at the origin, offset 0.2: attractor at (1.2, 0).
    let b = (1.0, 0.0);
    let g = (0.0, 0.0);
    assert_eq!(attractor(b, g, 0.2), (1.2, 0.0));
    // Between the charges at (1.1, 0): −(+x̂) + (−x̂) = (−2, 0), |U|/2 = 1.
    let u = field((1.1, 0.0), b, g, 0.2);
    assert!((u.0 + 2.0).abs() < 1e-12 && u.1.abs() < 1e-12);
    assert!((magnitude_beta((1.1, 0.0), b, g, 0.2, 60.0) - 1.0).abs() < 1e-12);
    // On the goal side at (0.5, 0): both unit vectors are −x̂ and cancel.
    assert!(magnitude_beta((0.5, 0.0), b, g, 0.2, 1.0).abs() < 1e-12);
    // At (1.1, 0.1): unit vectors (0.1,0.1)/√0.02 and (−0.1,0.1)/√0.02;
    // −r + a = (−0.2, 0)/√0.02 = (−√2, 0), so |U|/2 = √2/2 and ^2 = 0.5.
    let m = magnitude_beta((1.1, 0.1), b, g, 0.2, 2.0);
    assert!((m - 0.5).abs() < 1e-12, "{m}");
}

#[test]
fn goal_attractor_forbids_the_straight_approach_only() {
    // Box at (1, 0), goal at the origin: the lens spans the segment between them.
    let b = (1.0, 0.0);
    let g = (0.0, 0.0);
    let att = attractor_at(Attractor::Goal, b, g, 0.2);
    assert_eq!(att, g);
    let m = |p| magnitude_beta_between(p, b, att, 60.0);
    // On the segment (the straight path from the nest): |U|/2 = 1.
    assert!((m((0.5, 0.0)) - 1.0).abs() < 1e-12);
    assert!(m((0.6, 0.05)) > 0.2);
    // Behind the box, and well to the side: below ε, so approaching pays.
    assert!(m((1.5, 0.0)) < 1e-12);
    assert!(m((1.0, 0.6)) < 0.2);
    // Behind: the literal reading is unchanged.
    let behind = attractor_at(Attractor::Behind, b, g, 0.2);
    assert_eq!(behind, attractor(b, g, 0.2));
}

#[test]
fn bounded_and_symmetric_about_the_box_goal_line() {
    let b = (0.7, -1.1);
    let g = (0.0, 0.0);
    let axis = (
        (b.0 - g.0) / 1.3038404810405297,
        (b.1 - g.1) / 1.3038404810405297,
    );
    for i in 0..50 {
        for j in 0..50 {
            let p = (-2.5 + 0.1 * i as f64, -2.5 + 0.1 * j as f64);
            let m = magnitude_beta(p, b, g, 0.2, 1.0);
            assert!((0.0..=1.0).contains(&m));
            // Mirror p about the line through g and b.
            let t = (p.0 - g.0) * axis.0 + (p.1 - g.1) * axis.1;
            let foot = (g.0 + t * axis.0, g.1 + t * axis.1);
            let q = (2.0 * foot.0 - p.0, 2.0 * foot.1 - p.1);
            let mq = magnitude_beta(q, b, g, 0.2, 1.0);
            assert!((m - mq).abs() < 1e-9, "{p:?} {m} vs {q:?} {mq}");
        }
    }
}
