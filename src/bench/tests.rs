use super::report::{fmt_value, stats};
use super::setup::{drive, vmas_world_on};
use super::*;
use forage_sim::{RobotId, WorldConfig};
use rand::SeedableRng;

#[test]
fn median_and_format() {
    assert_eq!(stats(vec![3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
    assert_eq!(stats(vec![4.0, 1.0, 2.0, 3.0]).0, 2.5);
    assert_eq!(fmt_value(1234567.0), "1,234,567");
    assert_eq!(fmt_value(5.4321), "5.43");
}

#[test]
fn quick_sim_bench_runs() {
    let opts = BenchOptions {
        repeats: 1,
        ..BenchOptions::new(true)
    };
    let b = bench_sim(&opts);
    assert!(b.steps_per_s > 0.0 && b.scans_per_s > 0.0 && b.clone_us > 0.0);
    let sec = b.section();
    assert_eq!(sec.figures.len(), 5);
}

#[test]
fn quick_report_has_every_section_with_positive_figures() {
    let report = run_all(&BenchOptions::new(true));
    let names: Vec<&str> = report.sections.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, SECTIONS);
    for sec in &report.sections {
        assert!(!sec.figures.is_empty(), "section {} is empty", sec.name);
        for f in &sec.figures {
            for v in [f.value, f.min, f.max] {
                assert!(
                    v.is_finite() && v > 0.0,
                    "[{}] {} = {v}",
                    sec.name,
                    f.metric
                );
            }
            assert!(f.min <= f.value && f.value <= f.max, "{}: range", f.metric);
        }
    }
    // --quick skips the eigendecomposition and says so.
    let cma = &report.sections[3];
    assert!(cma.setup.contains("skipped"));
    assert!(!cma.figures.iter().any(|f| f.metric.contains("eigen")));
    // The JSON form parses back with every section.
    let v = report.to_json(&BenchOptions::new(true), 9.5);
    assert_eq!(
        v["sections"].as_array().map(|a| a.len()),
        Some(SECTIONS.len())
    );
    let i = &v["inputs"];
    assert_eq!(
        (i["command"].as_str(), i["quick"].as_bool()),
        (Some("bench"), Some(true))
    );
    assert_eq!(i["repeats"], 3);
    assert!(i["git_commit"].as_str().is_some_and(|c| !c.is_empty()));
    assert_eq!(i["wall_time_s"], 9.5);
}

#[test]
fn vmas_settings_scene_stays_physical_on_both_engines() {
    // dt = 0.1 s with one substep is 6× the default step: the bench's figure at
    // VMAS's settings only means something if the scene still behaves.
    for engine in [PhysicsEngine::Rapier, PhysicsEngine::Fast] {
        let mut w = vmas_world_on(engine);
        let arena = WorldConfig::default().arena;
        let (hw, hh) = (arena.width / 2.0, arena.height / 2.0);
        let mut rng = forage_sim::noise::SimRng::seed_from_u64(3);
        let start = w.robot_pose(RobotId(0));
        let mut moved: f64 = 0.0;
        for _ in 0..3_000 {
            drive(&mut w, &mut rng);
            w.step();
            for i in 0..w.n_robots() {
                let p = w.robot_pose(RobotId(i));
                assert!(p.x.is_finite() && p.y.is_finite() && p.theta.is_finite());
                assert!(
                    p.x.abs() < hw && p.y.abs() < hh,
                    "{engine:?}: robot {i} at {p:?}"
                );
            }
            let b = w.box_pose(forage_sim::BoxId(0));
            assert!(b.x.abs() < hw && b.y.abs() < hh, "{engine:?}: box at {b:?}");
            let p = w.robot_pose(RobotId(0));
            moved = moved.max((p.x - start.x).hypot(p.y - start.y));
        }
        assert!(moved > 0.5, "{engine:?}: robot 0 went only {moved} m");
    }
}

#[test]
fn only_runs_the_named_sections_in_report_order() {
    let opts = BenchOptions {
        repeats: 1,
        only: vec!["scaling".into(), "fuzzy".into()],
        ..BenchOptions::new(true)
    };
    let report = run_all(&opts);
    let names: Vec<&str> = report.sections.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["fuzzy", "scaling"]);
    // Both engines at five sizes, and four ratios to 3 robots each.
    assert_eq!(report.sections[1].figures.len(), 2 * (5 + 4));
}
