//! The picture of a recorded episode at one instant: what `forage render` and the
//! Python `render()` draw.
use forage_env::episode::Trace;

use crate::scene::{FormationMark, Scene};

/// The scene at macro step `k` of `trace`, with the paths walked so far, the
/// formation and its slots (none for end-to-end robots, which follow none) and
/// the robots' start marks.
pub fn scene_at(trace: &Trace, k: usize, label: Option<String>) -> Scene {
    let k = k.min(trace.worlds.len().saturating_sub(1));
    let mut scene = Scene::new(trace.worlds[k].clone());
    scene.nest = Some(trace.nest);
    let trails = trace.trails();
    scene.trails = trails.iter().map(|t| t[..=k].to_vec()).collect();
    scene.starts = trails.iter().filter_map(|t| t.first().copied()).collect();
    if let Some(f) = trace.formations.get(k).filter(|_| !trace.end_to_end) {
        scene.slots = f.slots.clone();
        scene.formation = Some(FormationMark {
            x: f.pose.x,
            y: f.pose.y,
            theta: f.pose.theta,
            radius: f.radius,
            alpha: f.alpha,
        });
    }
    scene.label = label;
    scene
}
