use super::*;

#[test]
fn scripted_push_delivers_the_box() {
    let cfg = WorldConfig::default();
    let mut frames = 0;
    let (w, trails, rep) = run_script(&cfg, &NestConfig::default(), 40.0, 3, 1.0, |_, _| {
        frames += 1
    })
    .unwrap();
    let t = rep.delivered_at.expect("box delivered");
    assert!(t < 35.0, "delivered at {t}");
    let b = w.box_pose(BoxId(0));
    assert!(NestConfig::default().contains(b.x, b.y));
    let moved = (rep.box_end.0 - rep.box_start.0).hypot(rep.box_end.1 - rep.box_start.1);
    assert!(moved > 0.5, "{moved}");
    // Every robot drove round the box (more than the straight 2 × 1.4 m there and back).
    assert!(
        rep.travelled.iter().all(|&d| d > 2.0),
        "{:?}",
        rep.travelled
    );
    assert_eq!(trails.len(), 3);
    assert!(frames >= (t as usize));
    // Same seed, same run.
    let (_, _, again) = run_script(&cfg, &NestConfig::default(), 40.0, 3, 1.0, |_, _| {}).unwrap();
    assert_eq!(rep.box_end, again.box_end);
}

#[test]
fn bad_seconds_and_config_files() {
    let cfg = WorldConfig::default();
    assert!(run_script(&cfg, &NestConfig::default(), -1.0, 0, 1.0, |_, _| {}).is_err());
    assert!(run_script(&cfg, &NestConfig::default(), f64::NAN, 0, 1.0, |_, _| {}).is_err());
    let dir = std::env::temp_dir().join(format!("forage-simcfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A full scenario file: only [world] is read here.
    let full = dir.join("full.toml");
    std::fs::write(
        &full,
        "[world.boxes]\nmass = 2.0\n\n[task]\nmax_steps = 10\n",
    )
    .unwrap();
    assert_eq!(load_world_config(&full).unwrap().0.boxes.mass, 2.0);
    // The nest: [task.nest], or an old file's [world.nest]; not both.
    for (i, table) in ["task", "world"].iter().enumerate() {
        let p = dir.join(format!("nest{i}.toml"));
        std::fs::write(&p, format!("[{table}.nest]\nx = 1.0\n")).unwrap();
        let (world, nest) = load_world_config(&p).unwrap();
        assert_eq!((world, nest.x), (WorldConfig::default(), 1.0));
    }
    let both = dir.join("both.toml");
    std::fs::write(&both, "[world.nest]\nx = 1.0\n[task.nest]\nx = 1.0\n").unwrap();
    let e = format!("{:#}", load_world_config(&both).unwrap_err());
    assert!(
        e.contains("[world.nest]") && e.contains("[task.nest]"),
        "{e}"
    );
    // A wrong value is an error that names the field.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "[world.boxes]\nmass = -2.0\n").unwrap();
    let e = format!("{:#}", load_world_config(&bad).unwrap_err());
    assert!(e.contains("mass"), "{e}");
    let junk = dir.join("junk.toml");
    std::fs::write(&junk, "[world\n").unwrap();
    assert!(load_world_config(&junk).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}
