//! The shipped scenario equals the defaults, and bad configs fail with the field named.
use forage::config::Config;

#[test]
fn paper_toml_equals_the_defaults() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/configs/paper.toml");
    let c = Config::load(std::path::Path::new(path)).unwrap();
    // Its robot, LiDAR and noise come from configs/platforms/paper.toml.
    assert!(std::fs::read_to_string(path)
        .unwrap()
        .contains("platform = \"platforms/paper.toml\""));
    assert_eq!(c, Config::default());
    // And the written form (the platform's tables inline) round-trips.
    let again = Config::from_toml_str(&c.to_toml(), "roundtrip").unwrap();
    assert_eq!(again, c);
}

#[test]
fn errors_name_the_file_and_field() {
    let cases = [
        ("[swarm]\nrobots = 0\n", "swarm.robots"),
        ("[task]\nmax_steps = 0\n", "task.max_steps"),
        ("[task]\nbeta = -1.0\n", "task.beta"),
        ("[swarm.formation]\nleash = 0.0\n", "swarm.formation.leash"),
        ("[task]\nunknown_key = 1\n", "unknown_key"),
        ("[swarm]\nrobots = \"three\"\n", "robots"),
        ("[swarm]\ncontroller = \"neural\"\n", "controller"),
        ("[world.boxes]\nmass = -1.0\n", "mass"),
        ("[task]\nrotation_obs = \"sideways\"\n", "rotation_obs"),
        ("[task]\nwall_margin = 3.0\n", "task.wall_margin"),
        ("[world]\nplatform = \"none.toml\"\n", "world.platform"),
        (
            "[world]\nplatform = \"none.toml\"\n[world.robot]\nmass = 1.0\n",
            "world.robot",
        ),
        ("[task.nest]\nx = 2.4\n", "task.nest.x"),
        ("[task.nest]\nradius = -0.1\n", "task.nest.radius"),
        ("[world.nest]\ny = -2.4\n", "task.nest.y"),
        ("[world.nest]\nr = 1\n", "unknown field `r`"),
        // Swarms that cannot be: too many to count, too many for the arena,
        // a U too wide for it, a box that would overlap a wall.
        ("[swarm]\nrobots = 1001\n", "1 to 1000 robots"),
        (
            "[swarm]\nrobots = 500\n",
            "more than half of the 5 × 5 m arena",
        ),
        ("[swarm]\nrobots = 100\n", "m from its centre at the start"),
        ("[world.boxes]\nsize = 1.0\n", "world.boxes.size = 1 m"),
    ];
    for (text, field) in cases {
        let e = Config::from_toml_str(text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.toml"), "{e}");
        assert!(e.contains(field), "expected `{field}` in: {e}");
    }
    // At the limits the other way: the largest preset and 1 robot are fine.
    Config::from_toml_str("[swarm]\nrobots = 1\n", "one.toml").unwrap();
    forage_env::presets::scale(100).unwrap();
}

#[test]
fn the_nest_is_read_from_task_nest_or_an_old_files_world_nest() {
    let new = Config::from_toml_str("[task.nest]\nx = 1.0\nradius = 0.5\n", "new.toml").unwrap();
    assert_eq!((new.task.nest.x, new.task.nest.radius), (1.0, 0.5));
    let old_text = "[world.nest]\nx = 1.0\nradius = 0.5\n\n[world.boxes]\nmass = 2.0\n";
    let old = Config::from_toml_str(old_text, "old.toml").unwrap();
    assert_eq!(old.task.nest, new.task.nest);
    assert_eq!(old.world.boxes.mass, 2.0);
    // The same from JSON (Python's dicts).
    let json = r#"{"world": {"nest": {"x": 1.0, "radius": 0.5}}}"#;
    assert_eq!(
        Config::from_json_str(json, "d").unwrap().task.nest,
        new.task.nest
    );
    // Written back, it is [task.nest].
    assert!(old.to_toml().contains("[task.nest]"), "{}", old.to_toml());
    assert!(!old.to_toml().contains("[world.nest]"));
    // Both at once: an error naming both places.
    for text in [
        "[world.nest]\nx = 1.0\n[task.nest]\nx = 1.0\n",
        "[task]\nnest = { x = 1.0 }\n[world]\nnest = { x = 1.0 }\n",
    ] {
        let e = Config::from_toml_str(text, "both.toml")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("both.toml") && e.contains("[world.nest]") && e.contains("[task.nest]"),
            "{e}"
        );
    }
}
