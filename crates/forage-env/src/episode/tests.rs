use super::*;

fn ep(success: bool, d: f64, steps: usize) -> EpisodeStats {
    EpisodeStats {
        success,
        final_distance: d,
        steps,
        ..EpisodeStats::default()
    }
}

#[test]
fn summary_matches_hand_computation() {
    let s = Summary::of(&[
        ep(true, 0.0, 100),
        ep(false, 1.0, 700),
        ep(false, 2.0, 700),
        ep(true, 0.0, 300),
    ]);
    assert_eq!(s.episodes, 4);
    assert_eq!(s.successes, 2);
    assert!((s.success_rate - 0.5).abs() < 1e-12);
    assert!((s.fail_distance_mean_cm - 150.0).abs() < 1e-9);
    // Sample std of {100, 200} cm = 70.71…
    assert!((s.fail_distance_std_cm - 50.0 * 2f64.sqrt()).abs() < 1e-9);
    assert!((s.cv - s.fail_distance_std_cm / 150.0 * 100.0).abs() < 1e-9);
    assert!((s.mean_success_steps - 200.0).abs() < 1e-12);
}

#[test]
fn reached_box_rate_and_case_shares_count_steps() {
    let mut a = ep(true, 0.0, 10);
    a.case_steps = [1, 3, 4, 2];
    a.reached_box = Some(3);
    let mut b = ep(false, 1.0, 10);
    b.case_steps = [0, 0, 0, 10];
    let s = Summary::of(&[a, b]);
    assert!((s.reached_box_rate - 0.5).abs() < 1e-12);
    let c = &s.reward_cases;
    assert_eq!(
        (c.goal, c.approach, c.push, c.other),
        (0.05, 0.15, 0.2, 0.6)
    );
}

#[test]
fn episodes_csv_has_one_row_per_episode() {
    let text = episodes_csv(&[ep(true, 0.0, 100), ep(false, 1.25, 700)]);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], EPISODES_CSV_HEADER);
    assert_eq!(lines.len(), 3);
    assert_eq!(lines[2], "1,0,false,0,700,125,0,,0,0,0");
}

#[test]
fn seeds_differ_across_domains_and_indices() {
    let mut seen = std::collections::HashSet::new();
    for d in [SeedDomain::Train, SeedDomain::Eval] {
        for g in 0..50 {
            for i in 0..30 {
                assert!(seen.insert(episode_seed(d, 7, g, i)));
            }
        }
    }
}
