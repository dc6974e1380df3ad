use super::*;
use crate::task::Foraging;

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
    // The safety columns: no contacts, no wall gap measured, no speed near anything.
    assert_eq!(
        lines[2],
        "1,0,false,0,700,125,0,,0,0,0,0,0,0,0,0,,0,0,0,0,,0"
    );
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

fn short_env(steps: usize) -> Foraging {
    let mut c = crate::config::Config::default();
    c.task.max_steps = steps;
    Foraging::new(&c.world, &c.swarm, &c.task).unwrap()
}

#[test]
fn a_trace_records_every_instant_and_changes_nothing() {
    let env = short_env(40);
    let seeds = eval_seeds(5, 2);
    let d = crate::driver::ScriptedDriver::new();
    let plain = run_many(&env, &d, &seeds);
    let traced = run_many_traced(&env, &d, &seeds);
    for (p, (s, t)) in plain.iter().zip(&traced) {
        assert_eq!(p, s, "recording must not change the episode");
        assert_eq!(t.seed, p.seed);
        assert_eq!(t.worlds.len(), s.steps + 1);
        assert_eq!(t.formations.len(), t.worlds.len());
        assert_eq!(t.steps.len(), t.worlds.len());
        assert_eq!(t.beam_angles.len(), 13);
        let (last, rest) = t.steps.split_last().unwrap();
        assert!(last.action.is_none() && last.reward.is_none());
        assert!(rest.iter().all(|k| k.action.is_some() && k.case.is_some()));
        assert!(t.steps[0].lidar.is_empty());
        assert!(rest[1..]
            .iter()
            .all(|k| k.lidar.len() == 3 && k.lidar[0].len() == 13));
        // The recorded cases and rewards are the episode's.
        let mut cases = [0usize; 4];
        for k in rest {
            cases[k.case.unwrap().index()] += 1;
        }
        assert_eq!(cases, s.case_steps);
        let ret: f64 = rest.iter().map(|k| k.reward.unwrap()).sum();
        assert!((ret - s.ret).abs() < 1e-9);
    }
}

#[test]
fn trace_csv_round_trips_exactly() {
    let env = short_env(25);
    let d = crate::driver::ScriptedDriver::new();
    let (_, t) = run_many_traced(&env, &d, &eval_seeds(1, 1)).remove(0);
    let text = t.to_csv(3);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), t.worlds.len() + 1);
    let header: Vec<&str> = lines[0].split(',').collect();
    assert_eq!(header.len(), t.csv_header().len());
    // 26 fixed, 6 safety, 3 robots x 6, 3 slots x 2, 1 box x 5, 13 beam angles, 3 x 13 scans.
    assert_eq!(header.len(), 26 + 6 + 18 + 6 + 5 + 13 + 39);
    assert!(lines[1].starts_with("3,"), "episode column: {}", lines[1]);
    let back = Trace::from_csv(&text, "t.csv").unwrap();
    assert_eq!(back, t);
    // The safety measures so far only grow, and the last row's are the episode's.
    let z: Vec<_> = t.steps.iter().map(|s| s.safety).collect();
    assert!(z
        .windows(2)
        .all(|w| w[1].robot_contacts >= w[0].robot_contacts
            && w[1].robot_contact_s >= w[0].robot_contact_s
            && w[1].peak_speed_near_mps >= w[0].peak_speed_near_mps));
    assert_eq!(z.last().copied(), Some(env_stats_safety(&env)));
    // A trace written before the safety columns reads as no contacts.
    let old: String = text
        .lines()
        .map(|l| {
            let mut f: Vec<&str> = l.split(',').collect();
            f.drain(26..32);
            f.join(",") + "\n"
        })
        .collect();
    let back = Trace::from_csv(&old, "old.csv").unwrap();
    assert!(back.steps.iter().all(|s| s.safety == Default::default()));
    assert_eq!(back.worlds, t.worlds);
}

/// The safety measures of the traced episode, run again untraced.
fn env_stats_safety(env: &crate::task::Foraging) -> crate::swarm::Safety {
    let d = crate::driver::ScriptedDriver::new();
    crate::episode::run_many(env, &d, &eval_seeds(1, 1))[0].safety
}

#[test]
fn a_bad_trace_csv_names_line_and_column() {
    let env = short_env(5);
    let d = crate::driver::ScriptedDriver::new();
    let (_, t) = run_many_traced(&env, &d, &eval_seeds(1, 1)).remove(0);
    let text = t.to_csv(0);
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let col = lines[0].split(',').position(|c| c == "robot1_y").unwrap();
    let mut f: Vec<String> = lines[3].split(',').map(str::to_string).collect();
    f[col] = "abc".into();
    lines[3] = f.join(",");
    let e = Trace::from_csv(&lines.join("\n"), "t.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("t.csv: line 4, column `robot1_y`"), "{e}");
    let e = Trace::from_csv("a,b\n1,2\n", "x.csv")
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.csv") && e.contains("episode"), "{e}");
}

#[test]
fn wilson_intervals_match_published_values() {
    // Newcombe (1998), table I: 81/263 -> 0.2553-0.3662; 15/148 -> 0.0624-0.1605.
    let [lo, hi] = wilson95(81, 263).unwrap();
    assert!(
        (lo - 0.2553).abs() < 5e-5 && (hi - 0.3662).abs() < 5e-5,
        "{lo} {hi}"
    );
    let [lo, hi] = wilson95(15, 148).unwrap();
    assert!(
        (lo - 0.0624).abs() < 5e-5 && (hi - 0.1605).abs() < 5e-5,
        "{lo} {hi}"
    );
    // 0 of 10 and 10 of 10: one-sided, inside [0, 1], not empty.
    let [lo, hi] = wilson95(0, 10).unwrap();
    assert!(lo == 0.0 && (hi - 0.2775).abs() < 5e-5, "{lo} {hi}");
    let [lo, hi] = wilson95(10, 10).unwrap();
    assert!((lo - 0.7225).abs() < 5e-5 && hi == 1.0, "{lo} {hi}");
    assert_eq!(wilson95(0, 0), None);
    assert_eq!(Summary::of(&[]).success_ci95, None);
}

#[test]
fn summary_json_has_null_for_figures_that_do_not_exist_and_reads_back() {
    let s = Summary {
        episodes: 4,
        successes: 3,
        success_rate: 0.75,
        success_ci95: wilson95(3, 4),
        fail_distance_mean_cm: 120.0,
        mean_success_steps: 200.0,
        mean_return: 5.0,
        ..Summary::default()
    };
    let v = serde_json::to_value(&s).unwrap();
    // One failure: a mean distance, but no spread (and so no CV).
    assert_eq!(v["fail_distance_mean_cm"], 120.0);
    assert!(
        v["fail_distance_std_cm"].is_null() && v["cv"].is_null(),
        "{v}"
    );
    assert_eq!(v["mean_success_steps"], 200.0);
    assert_eq!(serde_json::from_value::<Summary>(v).unwrap(), s);
    // Nothing succeeded / nothing failed.
    let none_won = Summary {
        episodes: 2,
        ..Summary::default()
    };
    let v = serde_json::to_value(&none_won).unwrap();
    assert!(v["mean_success_steps"].is_null(), "{v}");
    let all_won = Summary {
        episodes: 2,
        successes: 2,
        success_rate: 1.0,
        ..Summary::default()
    };
    let v = serde_json::to_value(&all_won).unwrap();
    assert!(v["fail_distance_mean_cm"].is_null(), "{v}");
    assert_eq!(all_won.success_with_ci(0), "100 % (34–100)");
    assert_eq!(rate_with_ci(0, 0, 1), "—");
    assert_eq!(s.success_with_ci(0), "75 % (30–95)");
}

#[test]
fn behaviour_shares_are_of_the_summed_counts_and_null_without_a_denominator() {
    let mut a = ep(true, 0.0, 10);
    a.behaviour = Behaviour {
        clipped_steps: 10,
        in_u_steps: 4,
        in_u_homeward_steps: 2,
        approach_moves: 0,
        withheld_steps: 0,
        first_touch_deg: Some(170.0),
    };
    let mut b = ep(false, 1.0, 30);
    b.behaviour.first_touch_deg = Some(40.0);
    b.behaviour.in_u_steps = 4;
    let s = Summary::of(&[a, b.clone()]);
    let h = &s.behaviour;
    assert_eq!((h.clipped, h.box_in_u, h.in_u_homeward), (0.25, 0.2, 0.05));
    assert_eq!(h.withheld, None);
    assert_eq!(h.first_touch_mean_deg, Some(105.0));
    assert_eq!(h.first_touch_far, Some(0.5));
    let json = serde_json::to_string(&s).unwrap();
    assert!(json.contains("\"withheld\":null"), "{json}");
    assert_eq!(serde_json::from_str::<Summary>(&json).unwrap(), s);
    b.behaviour = Behaviour::default();
    let none = Summary::of(&[b]).behaviour;
    assert_eq!(
        (none.first_touch_mean_deg, none.first_touch_far),
        (None, None)
    );
}
