//! The foraging MDP: reward cases of equation (7), observation invariance, determinism.
use forage::config::Config;
use forage::driver::ScriptedDriver;
use forage::episode::{episode_seed, run_many, SeedDomain};
use forage::sim::Pose;
use forage::task::{Foraging, RewardCase, RewardInputs, TaskConfig};

fn inputs(in_goal: bool, at_box: bool, sb: (f64, f64), bg: (f64, f64), pot: f64) -> RewardInputs {
    RewardInputs {
        box_in_goal: in_goal,
        at_box,
        swarm_box: sb,
        box_goal: bg,
        potential: pot,
    }
}

#[test]
fn reward_cases_of_equation_7() {
    let t = TaskConfig::default();
    let case = |r: RewardInputs| t.reward(&r);
    // Box in goal wins over everything.
    assert_eq!(
        case(inputs(true, true, (1.0, 1.0), (1.0, 1.0), 0.9)),
        (RewardCase::Goal, 100.0)
    );
    // Approaching, low potential: +1.
    assert_eq!(
        case(inputs(false, false, (1.0, 0.9), (1.0, 1.0), 0.1)),
        (RewardCase::Approach, 1.0)
    );
    // Approaching but in the high-potential region: −1.
    assert_eq!(
        case(inputs(false, false, (1.0, 0.9), (1.0, 1.0), 0.3)),
        (RewardCase::Other, -1.0)
    );
    // Not approaching: −1.
    assert_eq!(
        case(inputs(false, false, (1.0, 1.1), (1.0, 1.0), 0.0)),
        (RewardCase::Other, -1.0)
    );
    // A change below improve_eps is not an improvement.
    assert_eq!(
        case(inputs(false, false, (1.0, 0.999), (1.0, 1.0), 0.0)),
        (RewardCase::Other, -1.0)
    );
    // At the box, box closer to goal: +5.
    assert_eq!(
        case(inputs(false, true, (0.3, 0.3), (1.0, 0.9), 0.9)),
        (RewardCase::Push, 5.0)
    );
    // At the box, box pushed away from the goal: −1 (approach never counts at the box).
    assert_eq!(
        case(inputs(false, true, (0.5, 0.3), (1.0, 1.1), 0.0)),
        (RewardCase::Other, -1.0)
    );
}

fn env() -> Foraging {
    let c = Config::default();
    Foraging::new(&c.world, &c.swarm, &c.task).unwrap()
}

/// Put the box and formation where we want them (robots on their slots).
fn place(e: &mut Foraging, boxp: (f64, f64), f: Pose) {
    e.reset_episode(3);
    let b = e.current_box().unwrap();
    e.world.set_box_pose(b, Pose::new(boxp.0, boxp.1, 0.0));
    e.swarm.formation.pose = f;
    let robots = e.swarm.robots.clone();
    for (i, r) in robots.into_iter().enumerate() {
        let (x, y) = e.swarm.formation.target_of(i);
        e.world.set_robot_pose(r, Pose::new(x, y, f.theta));
    }
}

#[test]
fn observation_is_invariant_under_rotating_the_whole_scene() {
    // The arena is square and the nest at its centre, so a quarter turn about the
    // centre maps the scene onto itself.
    let mut a = env();
    let mut b = env();
    let (bx, by) = (1.3, -0.7);
    let f = Pose::new(-0.4, 0.9, 0.3);
    place(&mut a, (bx, by), f);
    let rot = |(x, y): (f64, f64)| (-y, x);
    let (rx, ry) = rot((f.x, f.y));
    place(
        &mut b,
        rot((bx, by)),
        Pose::new(rx, ry, f.theta + std::f64::consts::FRAC_PI_2),
    );
    let (mut oa, mut ob) = ([0.0; 6], [0.0; 6]);
    a.observe(&mut oa);
    b.observe(&mut ob);
    for i in 0..6 {
        assert!((oa[i] - ob[i]).abs() < 1e-9, "entry {i}: {oa:?} vs {ob:?}");
    }
    // And the observation does see the box: moving it changes the observation.
    place(&mut b, (bx + 0.5, by), f);
    b.observe(&mut ob);
    assert!((oa[0] - ob[0]).abs() > 1e-3);
}

#[test]
fn episodes_are_deterministic_and_thread_count_independent() {
    let e = env();
    let seeds: Vec<u64> = (0..4)
        .map(|i| episode_seed(SeedDomain::Eval, 9, 0, i))
        .collect();
    let d = ScriptedDriver::new();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| run_many(&e, &d, &seeds));
    let b = two.install(|| run_many(&e, &d, &seeds));
    assert_eq!(a, b);
    // Different seeds give different episodes.
    assert_ne!(a[0], a[1]);
}

#[test]
fn scripted_baseline_delivers_most_boxes() {
    let e = env();
    let seeds: Vec<u64> = (0..10)
        .map(|i| episode_seed(SeedDomain::Eval, 4242, 0, i))
        .collect();
    let stats = run_many(&e, &ScriptedDriver::new(), &seeds);
    let wins = stats.iter().filter(|s| s.success).count();
    assert!(wins >= 5, "baseline delivered {wins}/10");
    for s in stats.iter().filter(|s| s.success) {
        // (The return may be negative: a slow delivery pays −1 for many steps.)
        assert!(s.steps < 700 && s.final_distance == 0.0);
        // A delivered box was reached first, and ended on the goal case.
        assert!(s.reached_box.is_some_and(|k| k < s.steps), "{s:?}");
        assert_eq!(s.case_steps[0], 1);
    }
    for s in &stats {
        // Every macro step fell in exactly one case of equation (7), and the
        // cases' rewards add up to the return.
        assert_eq!(s.case_steps.iter().sum::<usize>(), s.steps);
        let c = s.case_steps;
        let r = 100.0 * c[0] as f64 + c[1] as f64 + 5.0 * c[2] as f64 - c[3] as f64;
        assert_eq!(r, s.ret, "{s:?}");
    }
}

#[test]
fn reset_forgets_the_previous_episode() {
    use forage::learn::Env;
    // A reused environment must behave exactly like a fresh one after reset.
    let mut used = env();
    let mut obs = [0.0; 6];
    used.reset(1, &mut obs);
    for _ in 0..30 {
        used.step(&[1.0, 0.7, 0.3], &mut obs);
    }
    let mut fresh = env();
    let (mut a, mut b) = ([0.0; 6], [0.0; 6]);
    used.reset(2, &mut a);
    fresh.reset(2, &mut b);
    assert_eq!(a, b);
    for _ in 0..20 {
        let sa = used.step(&[0.5, -0.2, 0.0], &mut a);
        let sb = fresh.step(&[0.5, -0.2, 0.0], &mut b);
        assert_eq!(sa, sb);
        assert_eq!(a, b);
    }
    assert_eq!(used.stats(), fresh.stats());
}

/// The baseline's success over 10 evaluation episodes with `robots` robots and
/// a box of `mass` kg.
fn baseline_wins(robots: usize, mass: f64) -> usize {
    let mut cfg = Config::default();
    cfg.swarm.robots = robots;
    cfg.world.boxes.mass = mass;
    let e = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task).unwrap();
    let seeds: Vec<u64> = (0..10)
        .map(|i| episode_seed(SeedDomain::Eval, 4343, 0, i))
        .collect();
    let stats = run_many(&e, &ScriptedDriver::new(), &seeds);
    stats.iter().filter(|s| s.success).count()
}

#[test]
fn scripted_pair_pushes_side_by_side() {
    // Two robots do not enclose the box: the baseline must keep the pair
    // behind it instead of driving the formation through it (before the
    // paced push: 0–27 % of episodes).
    let wins = baseline_wins(2, 1.0);
    assert!(wins >= 5, "2 robots delivered {wins}/10");
}

#[test]
fn scripted_baseline_delivers_the_heaviest_box() {
    // 2 kg needs two robots' traction; the paced push waits for them.
    let wins = baseline_wins(3, 2.0);
    assert!(wins >= 5, "2 kg delivered {wins}/10");
}

#[test]
fn behaviour_counts_what_the_formation_did() {
    use forage::task::potential::Attractor;
    // The scripted driver goes round behind the box and pushes it home inside
    // the U: its first touches come from the far half, the box spends steps in
    // the U moving home, and each count stays within the episode's steps.
    let e = env();
    let seeds: Vec<u64> = (0..6)
        .map(|i| episode_seed(SeedDomain::Eval, 77, 0, i))
        .collect();
    let stats = run_many(&e, &ScriptedDriver::new(), &seeds);
    let mut far = 0;
    for s in &stats {
        let b = s.behaviour;
        assert!(b.in_u_homeward_steps <= b.in_u_steps && b.in_u_steps <= s.steps);
        assert!(b.withheld_steps <= b.approach_moves && b.clipped_steps <= s.steps);
        // The literal potential never withholds (its lens is inside "at the box").
        assert_eq!(b.withheld_steps, 0, "{s:?}");
        assert_eq!(b.first_touch_deg.is_some(), s.reached_box.is_some());
        if s.success {
            assert!(b.in_u_homeward_steps > 0, "{s:?}");
        }
        far += b.first_touch_deg.is_some_and(|d| d > 90.0) as usize;
    }
    assert!(far >= 4, "{stats:?}");

    // Outputs at ±1 are counted as clipped, outputs inside are not.
    let mut e = env();
    e.reset_episode(5);
    e.step_action(&[1.0, -0.3, 0.0]);
    e.step_action(&[0.5, 0.2, -0.1]);
    e.step_action(&[f64::NAN, 0.0, 0.0]);
    assert_eq!(e.stats().behaviour.clipped_steps, 2);

    // With the attractive charge at the goal, the lens spans the box–nest
    // segment: a swarm there driving at the box approaches but earns no +1.
    let mut c = Config::default();
    c.task.attractor = Attractor::Goal;
    let mut e = Foraging::new(&c.world, &c.swarm, &c.task).unwrap();
    place(&mut e, (1.5, 0.0), Pose::new(0.6, 0.0, 0.0));
    for _ in 0..3 {
        e.step_action(&[1.0, 0.0, 0.0]);
    }
    let b = e.stats().behaviour;
    assert!(
        b.approach_moves >= 2 && b.withheld_steps == b.approach_moves,
        "{b:?}"
    );
    assert_eq!(e.stats().case_steps[1], 0);
}
