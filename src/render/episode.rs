//! Pictures of a recorded episode: the final state with every robot's path, a
//! few snapshots (the paper's Figure 7), and an animation.
use std::path::{Path, PathBuf};

use crate::episode::Trace;
use crate::render::anim::{save_gif, GifOptions};
use crate::render::scene::save_png;
pub use forage_draw::episode::scene_at;

/// Write `episode.png` (final state and paths), `snapshot_NNN.png` at
/// `snapshots` evenly spaced steps, and `episode.gif`; returns the files written.
pub fn save_episode(
    trace: &Trace,
    dir: &Path,
    title: &str,
    snapshots: usize,
    gif: bool,
) -> anyhow::Result<Vec<PathBuf>> {
    use anyhow::Context;
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create folder {}", dir.display()))?;
    // Snapshots of an earlier, longer or shorter episode in the same folder would
    // be mistaken for this one's.
    let entries =
        std::fs::read_dir(dir).with_context(|| format!("cannot read folder {}", dir.display()))?;
    for e in entries.flatten() {
        let name = e.file_name();
        let name = name.to_string_lossy();
        if name.starts_with("snapshot_") && name.ends_with(".png") {
            std::fs::remove_file(e.path())
                .with_context(|| format!("cannot remove {}", e.path().display()))?;
        }
    }
    let last = trace.worlds.len().saturating_sub(1);
    let mut written = Vec::new();
    let label = |k: usize| {
        Some(format!(
            "{title}  step {k}  t = {:.0} s",
            trace.worlds[k].time
        ))
    };
    let p = dir.join("episode.png");
    save_png(&scene_at(trace, last, label(last)), &p, 700)?;
    written.push(p);
    for i in 0..snapshots {
        let k = if snapshots > 1 {
            i * last / (snapshots - 1)
        } else {
            last
        };
        let p = dir.join(format!("snapshot_{k:03}.png"));
        save_png(&scene_at(trace, k, label(k)), &p, 400)?;
        written.push(p);
    }
    if gif {
        let frames = (0..=last).map(|k| scene_at(trace, k, label(k)));
        let opts = GifOptions {
            every: (last / 150).max(1),
            ..GifOptions::default()
        };
        let p = dir.join("episode.gif");
        save_gif(&p, frames, &opts)?;
        written.push(p);
    }
    Ok(written)
}
