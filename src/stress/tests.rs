use super::*;

fn disc(x: f64, y: f64, r: f64) -> State {
    State {
        body: Body::Robot(0),
        x,
        y,
        theta: 0.0,
        vx: 0.0,
        vy: 0.0,
        omega: 0.0,
        mass: 1.0,
        inertia: 1.0,
        half: r,
        square: false,
    }
}

fn square(x: f64, y: f64, theta: f64, half: f64) -> State {
    State {
        body: Body::Box(0),
        theta,
        half,
        square: true,
        ..disc(x, y, 0.0)
    }
}

#[test]
fn overlap_depths_of_the_three_shape_pairs() {
    let eps = 1e-12;
    assert!((overlap(&disc(0.0, 0.0, 0.1), &disc(0.19, 0.0, 0.1)) - 0.01).abs() < eps);
    assert!(overlap(&disc(0.0, 0.0, 0.1), &disc(0.3, 0.0, 0.1)) < 0.0);
    // A disc 2 mm into a square's face, and one near its corner but outside.
    let s = square(0.0, 0.0, 0.0, 0.1);
    assert!((overlap(&disc(0.198, 0.0, 0.1), &s) - 0.002).abs() < eps);
    assert!(overlap(&s, &disc(0.2, 0.2, 0.1)) < 0.0);
    // A centre inside the square counts its depth too.
    assert!((overlap(&disc(0.05, 0.0, 0.1), &s) - 0.15).abs() < eps);
    // Squares: face to face 1 mm, and a 45° square whose corner reaches 1 mm in.
    assert!((overlap(&s, &square(0.199, 0.0, 0.0, 0.1)) - 0.001).abs() < eps);
    let d = 0.1 + 0.1 * std::f64::consts::SQRT_2 - 0.001;
    let turned = square(d, 0.0, std::f64::consts::FRAC_PI_4, 0.1);
    assert!((overlap(&s, &turned) - 0.001).abs() < 1e-9);
    assert!(overlap(&s, &square(0.0, 0.35, 0.3, 0.1)) < 0.0);
}

#[test]
fn a_violation_names_step_body_and_what() {
    let v = Violation {
        step: 17,
        body: Body::Box(2),
        what: "6.00 mm into robot 3".into(),
    };
    assert_eq!(v.to_string(), "step 17: box 2: 6.00 mm into robot 3");
    // The checker catches a body placed through a wall at step 0.
    let cfg = WorldConfig::default();
    let o = StressOptions {
        robots: 1,
        boxes: 0,
        steps: 0,
        ..StressOptions::default()
    };
    let mut w = stress_world(&cfg, &o).unwrap();
    w.set_robot_pose(
        RobotId(0),
        Pose::new(cfg.arena.width / 2.0 - 0.05, 0.0, 0.0),
    );
    let mut states = Vec::new();
    let mut rep = run_stress(&cfg, &o, &mut |_| {}).unwrap();
    let e = check(&w, &cfg, &o, 0, &mut states, &mut rep).unwrap_err();
    assert_eq!(e.body, Body::Robot(0));
    assert!(e.what.contains("into a wall"), "{e}");
}

/// 10⁵ physics steps (about 28 simulated minutes) of 10 robots and 3 boxes
/// under random commands: every step checked (`forage sim --stress`).
#[test]
fn hundred_thousand_random_steps_break_no_rule() {
    let o = StressOptions {
        steps: 100_000,
        robots: 10,
        boxes: 3,
        seed: 1,
        ..StressOptions::default()
    };
    let rep =
        run_stress(&WorldConfig::default(), &o, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(rep.steps, 100_000);
    // Random driving in a crowded arena does collide (else the test tests nothing).
    assert!(rep.contact_steps > 1_000, "{rep:?}");
    assert!(rep.max_speed > 0.2, "{rep:?}");
}
