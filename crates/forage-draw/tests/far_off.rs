//! A trace whose robot wanders to x ≈ 1.2·10¹⁷ m (a mutated trace the
//! `trace_csv` fuzzer found, kept as `data/far-robot-trace.csv`) draws
//! without panicking: the rasteriser is never handed such coordinates.
use forage_draw::episode::scene_at;
use forage_draw::scene::{render_rgb, SceneOptions};

#[test]
fn a_robot_far_outside_the_arena_draws_without_panicking() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/far-robot-trace.csv"
    );
    let text = std::fs::read_to_string(path).unwrap();
    let t = forage_env::episode::Trace::from_csv(&text, path).unwrap();
    assert!(t
        .trails()
        .iter()
        .flatten()
        .any(|p| p.0.abs() > 1e16 || p.1.abs() > 1e16));
    for k in 0..t.worlds.len() {
        let _ = render_rgb(&scene_at(&t, k, None), 64, &SceneOptions::default());
    }
}
