//! The occlusion rule (`swarm.slots = "occlusion"`): robots that push while
//! the box hides the nest and go round it otherwise deliver with swarms of
//! any size, and the paper's config stays what it was.
use forage_env::config::Config;
use forage_env::driver::ScriptedDriver;
use forage_env::episode::run_many;
use forage_env::swarm::{LowerLayer, SlotRule, SwarmConfig};
use forage_env::task::EpisodeStats;
use forage_env::task::Foraging;
use forage_env::Scenario;

/// Successes of the occlusion rule over `seeds` of `cfg`, on the fast engine.
fn successes(mut cfg: Config, seeds: &[u64]) -> usize {
    cfg.swarm.slots = SlotRule::Occlusion;
    cfg.world.physics.engine = forage_env::sim::PhysicsEngine::Fast;
    let env = Foraging::make(&cfg).unwrap();
    let stats: Vec<EpisodeStats> = run_many(&env, &ScriptedDriver::new(), seeds);
    stats.iter().filter(|s| s.success).count()
}

#[test]
fn twenty_robots_deliver_a_box_no_one_of_them_can_move() {
    // 2.5 kg: 6.1 N of floor friction against one robot's 5.7 N.
    let cfg = forage_env::presets::scale(20).unwrap();
    let seeds: Vec<u64> = (100..106).collect();
    assert!(successes(cfg, &seeds) >= 5, "fewer than 5 of 6 delivered");
}

#[test]
fn a_heavy_box_moves_only_with_two_pushers_and_does() {
    let mut cfg = Config::default();
    cfg.world.boxes.mass = 3.0;
    let seeds: Vec<u64> = (200..206).collect();
    assert!(successes(cfg, &seeds) >= 4, "fewer than 4 of 6 delivered");
}

#[test]
fn the_formation_is_the_default_and_stays_out_of_written_configs() {
    let paper = SwarmConfig::default();
    assert_eq!(paper.slots, SlotRule::Formation);
    let text = toml::to_string(&paper).unwrap();
    assert!(!text.contains("slots"), "{text}");
    let occ = SwarmConfig {
        slots: SlotRule::Occlusion,
        ..SwarmConfig::default()
    };
    let text = toml::to_string(&occ).unwrap();
    assert!(text.contains("slots = \"occlusion\""), "{text}");
    assert_eq!(toml::from_str::<SwarmConfig>(&text).unwrap(), occ);
}

#[test]
fn end_to_end_robots_cannot_take_occlusion_slots_nor_can_an_unknown_rule_be_read() {
    let cfg = SwarmConfig {
        slots: SlotRule::Occlusion,
        controller: LowerLayer::EndToEnd,
        ..SwarmConfig::default()
    };
    let e = cfg.validate().unwrap_err().to_string();
    assert!(e.contains("swarm.slots") && e.contains("end-to-end"), "{e}");
    let e = Config::from_toml_str("[swarm]\nslots = \"flock\"\n", "x.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("x.toml") && e.contains("slots"), "{e}");
}
