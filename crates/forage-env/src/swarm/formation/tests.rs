use super::*;

fn pose(x: f64, y: f64, theta: f64) -> Pose {
    Pose { x, y, theta }
}

#[test]
fn slots_leave_the_opening_on_the_heading() {
    for n in 1..=12 {
        let f = Formation::new(pose(1.0, -0.5, 0.3), 0.5, 1.2, n);
        let beta = f.beta();
        assert!((beta - (std::f64::consts::TAU - 1.2) / n as f64).abs() < 1e-12);
        for k in 0..n {
            let (x, y) = f.slot(k);
            let r = ((x - 1.0).powi(2) + (y + 0.5).powi(2)).sqrt();
            assert!((r - 0.5).abs() < 1e-12);
            // No slot inside the opening: its angle from the heading exceeds α/2.
            let off = wrap_angle(f.slot_angle(k) - 0.3).abs();
            assert!(off > 0.6 - 1e-9, "n={n} k={k} off={off}");
        }
        // Neighbours are β apart.
        for k in 1..n {
            let d = wrap_angle(f.slot_angle(k) - f.slot_angle(k - 1));
            assert!((d - beta).abs() < 1e-9);
        }
    }
}

#[test]
fn one_robot_sits_at_the_back() {
    let f = Formation::new(pose(0.0, 0.0, 0.0), 0.4, 1.0, 1);
    let (x, y) = f.slot(0);
    assert!((x + 0.4).abs() < 1e-12 && y.abs() < 1e-12);
}

#[test]
fn reassignment_untangles_crossed_robots() {
    let mut f = Formation::new(pose(0.0, 0.0, 0.0), 0.5, 1.5, 3);
    // Robots sit exactly on slots 2, 1, 0 but are assigned 0, 1, 2: robots 0 and
    // 2 would cross through the formation.
    let robots: Vec<(f64, f64)> = (0..3).rev().map(|k| f.slot(k)).collect();
    f.reassign(&robots);
    assert_eq!(f.slot_of, vec![2, 1, 0]);
    // And it is stable: asking again changes nothing.
    f.reassign(&robots);
    assert_eq!(f.slot_of, vec![2, 1, 0]);
}

#[test]
fn advance_clips_rates_and_respects_the_leash() {
    let cfg = FormationConfig::default();
    let mut f = Formation::new(pose(0.0, 0.0, 0.0), 0.35, cfg.alpha, 3);
    let on_slots = f.slots();
    // Robots on their slots: a huge forward rate is clipped to max_speed.
    f.advance_with(
        [10.0, 0.0, 0.0],
        1.0,
        &cfg,
        &on_slots,
        (2.5, 2.5),
        &mut Targets::new(),
    );
    assert!((f.pose.x - cfg.max_speed).abs() < 1e-12, "{}", f.pose.x);
    // Robots left far behind: the formation does not advance further, and is
    // pulled back to within the leash.
    let behind = vec![(-2.0, 0.3), (-2.2, 0.0), (-2.0, -0.3)];
    let before = f.pose.x;
    f.advance_with(
        [10.0, 0.0, 0.0],
        1.0,
        &cfg,
        &behind,
        (2.5, 2.5),
        &mut Targets::new(),
    );
    assert!(f.pose.x < before);
    assert!(f.lag(&behind) <= cfg.leash + 0.02, "{}", f.lag(&behind));
    // Radius stays within limits.
    f.advance_with(
        [0.0, 0.0, -100.0],
        10.0,
        &cfg,
        &behind,
        (2.5, 2.5),
        &mut Targets::new(),
    );
    assert_eq!(f.radius, cfg.radius_min);
}

#[test]
fn config_validation_names_the_field() {
    let c = FormationConfig {
        radius_min: -1.0,
        ..FormationConfig::default()
    };
    let e = c.validate().unwrap_err().to_string();
    assert!(e.contains("swarm.formation.radius_min"), "{e}");
}

#[test]
fn the_paper_u_is_kept_where_it_holds_the_box() {
    let c = FormationConfig::default();
    assert!(c.holds(3, 0.1, 0.2));
    assert_eq!(c.fitted(3, 0.1, 0.2), c);
    let off = FormationConfig {
        fit: false,
        ..FormationConfig::default()
    };
    assert_eq!(off.fitted(10, 0.1, 0.1), off);
}

#[test]
fn fitted_u_never_overlaps_and_its_mouth_fits_the_box() {
    let r = 0.1;
    for n in 2..=20 {
        for s in [0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4] {
            let f = FormationConfig::default().fitted(n, r, s);
            f.validate().unwrap();
            assert!(f.holds(n, r, s), "n = {n}, s = {s}: {f:?}");
            // Slots (and so the spawns, at the initial radius) never overlap:
            // every pair of robots, not only neighbours, is 2r + gap apart.
            for radius in [f.radius_min, f.radius, f.radius_max] {
                let u = Formation::new(Pose::new(0.3, -0.2, 0.7), radius, f.alpha, n);
                let slots = u.slots();
                for i in 0..n {
                    for j in i + 1..n {
                        let d = (slots[i].0 - slots[j].0).hypot(slots[i].1 - slots[j].1);
                        assert!(
                            d >= 2.0 * r + NEIGHBOUR_GAP - 1e-6,
                            "n = {n}, s = {s}, C = {radius}: slots {i} and {j} {d} m apart"
                        );
                    }
                }
            }
            // The mouth is no wider than the box; two robots stand behind it.
            let (_, mouth) = u_gaps(f.alpha, f.radius_min, n, r);
            if n == 2 {
                assert!(mouth < s, "n = 2, s = {s}: gap {mouth}");
            } else {
                assert!(
                    mouth <= s + MOUTH_TOLERANCE,
                    "n = {n}, s = {s}: mouth {mouth}"
                );
            }
        }
    }
}

#[test]
fn a_slot_past_the_wall_is_chased_at_the_wall_and_does_not_freeze_the_formation() {
    let cfg = FormationConfig::default();
    // A U against the right wall (reach 2.0): its back slot lies at x = 2.3.
    let mut f = Formation::new(pose(1.8, 0.0, std::f64::consts::PI), 0.5, cfg.alpha, 3);
    f.reach = (2.0, 2.0);
    let back = f.slot_of.iter().position(|&k| f.slot(k).0 > 2.0).unwrap();
    assert!(f.slot(f.slot_of[back]).0 > 2.2);
    assert_eq!(f.target_of(back).0, 2.0);
    // Robots on their reachable targets do not lag, so the formation advances
    // at its full speed (before: the back robot, pressed on the wall 0.3 m
    // from its slot, held the mean lag at the leash).
    let robots: Vec<_> = (0..3).map(|i| f.target_of(i)).collect();
    assert!(f.lag(&robots) < 1e-12);
    let x0 = f.pose.x;
    f.advance_with(
        [-cfg.max_speed, 0.0, 0.0],
        1.0,
        &cfg,
        &robots,
        (2.5, 2.5),
        &mut Targets::new(),
    );
    assert!((x0 - f.pose.x + cfg.max_speed).abs() < 1e-9, "{}", f.pose.x);
}

/// The wrap as it was before its fast path: rem_euclid (an fmod) always.
fn wrap_angle_reference(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut r = a.rem_euclid(tau);
    if r > std::f64::consts::PI {
        r -= tau;
    }
    r
}

/// wrap_angle's fast path (no fmod below a turn) gives the same bits as
/// rem_euclid everywhere: random angles of every scale, both signs, and the
/// edges (0, ±π, ±τ and their neighbours, tiny, huge, infinite, NaN).
#[test]
fn wrap_angle_fast_path_is_bitwise_rem_euclid() {
    use rand::{RngExt, SeedableRng};
    let (pi, tau) = (std::f64::consts::PI, std::f64::consts::TAU);
    let mut cases = vec![
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        1e-300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        f64::MAX,
        1e17,
    ];
    for e in [pi, tau, 2.0 * tau, 3.0 * pi] {
        for v in [e, e.next_up(), e.next_down()] {
            cases.extend([v, -v]);
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    for scale in [1e-6, 0.1, 1.0, pi, tau, 7.0, 100.0, 1e6] {
        for _ in 0..20_000 {
            cases.push(rng.random_range(-scale..scale));
        }
    }
    for a in cases {
        let (got, want) = (wrap_angle(a), wrap_angle_reference(a));
        assert_eq!(got.to_bits(), want.to_bits(), "wrap_angle({a:e})");
    }
}

/// The cached targets follow every change of the formation, made from
/// outside between calls (pose, radius, opening, assignment, reach), and are
/// always the bits of target_of.
#[test]
fn cached_targets_follow_every_change_of_the_formation() {
    let mut f = Formation::new(pose(0.2, -0.1, 0.4), 0.35, 1.5, 3);
    let mut t = Targets::new();
    let check = |t: &mut Targets, f: &Formation| {
        let want: Vec<_> = (0..f.len()).map(|i| f.target_of(i)).collect();
        let bits = |v: &[(f64, f64)]| {
            v.iter()
                .map(|p| (p.0.to_bits(), p.1.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(bits(t.of(f)), bits(&want));
    };
    check(&mut t, &f);
    check(&mut t, &f);
    f.pose.x = 1.0;
    check(&mut t, &f);
    f.pose.theta = -2.0;
    check(&mut t, &f);
    f.radius = 0.5;
    check(&mut t, &f);
    f.alpha = 0.9;
    check(&mut t, &f);
    f.slot_of = vec![2, 0, 1];
    check(&mut t, &f);
    f.reach = (1.05, 0.2);
    check(&mut t, &f);
    f.pose.y = 0.0;
    check(&mut t, &f);
    f.pose.y = -0.0;
    check(&mut t, &f);
    f.slot_of = vec![0, 1];
    check(&mut t, &f);
    // advance_with with a kept cache is advance_with with a fresh one.
    let cfg = FormationConfig::default();
    let robots = [(0.9, 0.1), (1.4, -0.3), (0.2, 0.5), (3.0, 3.0)];
    for n in [3, 4] {
        let (mut a, mut b) = (Formation::new(pose(0.5, 0.2, 1.0), 0.35, 1.5, n), None);
        let mut t = Targets::new();
        for step in 0..50 {
            let rates = [0.15, 0.6 * (step as f64 * 0.3).sin(), -0.05];
            let c = b.get_or_insert_with(|| a.clone());
            let fresh = &mut Targets::new();
            a.advance_with(rates, 1.0 / 15.0, &cfg, &robots[..n], (1.0, 1.0), fresh);
            c.advance_with(rates, 1.0 / 15.0, &cfg, &robots[..n], (1.0, 1.0), &mut t);
            assert!(a.same_bits(c), "n {n} step {step}: {a:?} vs {c:?}");
        }
    }
}

#[test]
fn row_counts_share_the_slots_by_row_length() {
    for n in 1..=120 {
        for rows in 1..=MAX_ROWS {
            let c = row_counts(n, rows, 0.5, 0.25);
            assert_eq!(c.iter().sum::<usize>(), n, "n = {n}, rows = {rows}");
            assert_eq!(c.len(), rows.min(n));
            assert!(c.iter().all(|&m| m >= 1));
            // Longer rows never hold fewer slots (the shares grow outward).
            if n >= 4 * rows {
                assert!(c.windows(2).all(|w| w[0] <= w[1] + 1), "{n} {rows}: {c:?}");
            }
        }
    }
    assert_eq!(row_counts(20, 2, 0.5, 0.25), vec![8, 12]);
}

#[test]
fn a_fitted_u_of_several_rows_keeps_every_gap_and_is_smaller_than_one_row() {
    let r = 0.1;
    for (n, s) in [(20, 0.2), (20, 0.5), (50, 0.8), (100, 1.15)] {
        let one = FormationConfig::default().fitted(n, r, s);
        let auto = FormationConfig {
            rows: 0,
            ..FormationConfig::default()
        }
        .fitted(n, r, s);
        auto.validate().unwrap();
        assert!(auto.rows >= 2, "n = {n}: {} rows", auto.rows);
        assert!(
            auto.outer_radius(auto.radius_min) < one.radius_min,
            "n = {n}"
        );
        // No two slots closer than two radii and the gap, in any row or across
        // rows, at every radius the policy can choose.
        for radius in [auto.radius_min, auto.radius, auto.radius_max] {
            let f = FormationConfig {
                radius,
                ..auto.clone()
            }
            .start(Pose::new(0.0, 0.0, 0.3), n);
            assert_eq!(f.rows, auto.row_counts(n));
            let slots = f.slots();
            for i in 0..n {
                for j in i + 1..n {
                    let d = (slots[i].0 - slots[j].0).hypot(slots[i].1 - slots[j].1);
                    assert!(d >= 2.0 * r + NEIGHBOUR_GAP - 1e-6, "n = {n}: {i}–{j} {d}");
                }
                // Each slot on its row's circle.
                let (row, _) = f.row_of(i);
                let d = slots[i].0.hypot(slots[i].1);
                assert!((d - f.row_radius(row)).abs() < 1e-9);
            }
        }
        // The inner row's mouth spans the box.
        let (_, mouth) = u_gaps(auto.alpha, auto.radius_min, auto.row_counts(n)[0], r);
        assert!(
            mouth <= s + MOUTH_TOLERANCE && mouth > 0.0,
            "n = {n}: mouth {mouth}"
        );
    }
    // The paper's U is one row, unchanged, even when rows are fitted.
    let paper = FormationConfig {
        rows: 0,
        ..FormationConfig::default()
    };
    let fitted = paper.fitted(3, r, 0.2);
    assert_eq!(fitted.rows, 1);
    assert_eq!(fitted.radius_min, FormationConfig::default().radius_min);
}

#[test]
fn reassignment_in_rows_puts_the_nearest_robots_in_the_inner_row() {
    let cfg = FormationConfig {
        rows: 3,
        ..FormationConfig::default()
    }
    .fitted(30, 0.1, 0.5);
    let mut f = cfg.start(Pose::new(0.0, 0.0, 0.0), 30);
    // Robots on the slots in reverse order: every robot sits on another slot.
    let robots: Vec<(f64, f64)> = (0..30).rev().map(|k| f.slot(k)).collect();
    f.reassign(&robots);
    for (i, &(x, y)) in robots.iter().enumerate() {
        let (sx, sy) = f.slot(f.slot_of[i]);
        assert!(
            (sx - x).hypot(sy - y) < 1e-9,
            "robot {i} not on its own slot"
        );
    }
}
