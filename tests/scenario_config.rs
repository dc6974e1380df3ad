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
        ("[world.boxes]\nmass = -1.0\n", "mass"),
        ("[task]\nrotation_obs = \"sideways\"\n", "rotation_obs"),
        ("[task]\nwall_margin = 3.0\n", "task.wall_margin"),
        ("[world]\nplatform = \"none.toml\"\n", "world.platform"),
        (
            "[world]\nplatform = \"none.toml\"\n[world.robot]\nmass = 1.0\n",
            "world.robot",
        ),
    ];
    for (text, field) in cases {
        let e = Config::from_toml_str(text, "bad.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.toml"), "{e}");
        assert!(e.contains(field), "expected `{field}` in: {e}");
    }
}
