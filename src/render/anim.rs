//! Animated GIFs of a sequence of scenes (an episode), written atomically.
use super::io::write_atomic;
use super::scene::{render_rgb, Scene, SceneOptions};
use anyhow::{bail, Context, Result};
use std::borrow::Borrow;
use std::path::Path;

/// How an animation is made.
#[derive(Clone, Debug, PartialEq)]
pub struct GifOptions {
    /// Frame width in pixels (height follows the arena's aspect ratio).
    pub width_px: u32,
    /// Delay between frames (ms; GIF stores centiseconds, so it is rounded to 10 ms, min 20 ms).
    pub delay_ms: u32,
    /// Keep one frame out of `every` (1 = all); the last frame is always kept.
    pub every: usize,
    /// Extra delay on the last frame (ms), so the final state can be seen before the loop restarts.
    pub hold_last_ms: u32,
    /// NeuQuant speed 1..=30 (higher = faster, coarser palette).
    pub quantise_speed: i32,
    /// Loop forever (otherwise play once).
    pub repeat: bool,
    /// How the scenes are drawn.
    pub scene: SceneOptions,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            width_px: 400,
            delay_ms: 80,
            every: 1,
            hold_last_ms: 1500,
            quantise_speed: 10,
            repeat: true,
            scene: SceneOptions::default(),
        }
    }
}

fn centis(ms: u32) -> u16 {
    // Browsers treat delays below 2 cs as 10 cs, so 2 cs is the useful minimum.
    ((ms + 5) / 10).clamp(2, u16::MAX as u32) as u16
}

/// Encode the frames as an animated GIF, in memory.
pub fn encode_gif<I>(frames: I, opts: &GifOptions) -> Result<Vec<u8>>
where
    I: IntoIterator,
    I::Item: Borrow<Scene>,
{
    if opts.every == 0 {
        bail!("gif: `every` must be ≥ 1 (keep one frame out of every N)");
    }
    if !(1..=30).contains(&opts.quantise_speed) {
        bail!(
            "gif: quantise_speed = {} must be in 1..=30",
            opts.quantise_speed
        );
    }
    // The encoder owns its buffer and hands it back, trailer written, from `into_inner`.
    let mut enc: Option<gif::Encoder<Vec<u8>>> = None;
    let mut size = (0u16, 0u16);
    // One frame is held back so that the last one can get the longer delay.
    let mut pending: Option<gif::Frame<'static>> = None;
    let mut last_kept = usize::MAX;
    let mut last_seen: Option<(usize, Scene)> = None;
    let delay = centis(opts.delay_ms);
    let write = |enc: &mut gif::Encoder<Vec<u8>>, f: &gif::Frame| -> Result<()> {
        enc.write_frame(f).context("gif: cannot write frame")
    };
    let make = |scene: &Scene, size: &mut (u16, u16)| -> Result<gif::Frame<'static>> {
        let img = render_rgb(scene, opts.width_px, &opts.scene)?;
        let (w, h) = (
            u16::try_from(img.width).context("gif: frame too wide")?,
            u16::try_from(img.height).context("gif: frame too tall")?,
        );
        if *size != (0, 0) && *size != (w, h) {
            bail!(
                "gif: frame size changed from {}×{} to {w}×{h} px (all scenes must share the arena size)",
                size.0,
                size.1
            );
        }
        *size = (w, h);
        let mut rgba = img.to_rgba();
        let mut f = gif::Frame::from_rgba_speed(w, h, &mut rgba, opts.quantise_speed);
        f.delay = delay;
        Ok(f)
    };
    for (i, item) in frames.into_iter().enumerate() {
        let scene = item.borrow();
        if i % opts.every == 0 {
            let f = make(scene, &mut size)?;
            let e = match enc.as_mut() {
                Some(e) => e,
                None => {
                    let mut e = gif::Encoder::new(Vec::new(), size.0, size.1, &[])
                        .context("gif: cannot start")?;
                    if opts.repeat {
                        e.set_repeat(gif::Repeat::Infinite)
                            .context("gif: cannot set repeat")?;
                    }
                    enc.insert(e)
                }
            };
            if let Some(p) = pending.take() {
                write(e, &p)?;
            }
            pending = Some(f);
            last_kept = i;
            last_seen = None;
        } else {
            // Cloning only the frames that might end up last keeps the final state visible.
            last_seen = Some((i, scene.clone()));
        }
    }
    if let Some((i, scene)) = last_seen {
        if i != last_kept {
            let f = make(&scene, &mut size)?;
            if let (Some(e), Some(p)) = (enc.as_mut(), pending.take()) {
                write(e, &p)?;
            }
            pending = Some(f);
        }
    }
    let (Some(mut e), Some(mut last)) = (enc, pending) else {
        bail!("gif: no frames to write");
    };
    last.delay = centis(opts.delay_ms + opts.hold_last_ms);
    write(&mut e, &last)?;
    e.into_inner().context("gif: cannot finish")
}

/// Write the frames as an animated GIF, atomically (temporary file, then rename).
pub fn save_gif<I>(path: &Path, frames: I, opts: &GifOptions) -> Result<()>
where
    I: IntoIterator,
    I::Item: Borrow<Scene>,
{
    let bytes = encode_gif(frames, opts).with_context(|| format!("writing {}", path.display()))?;
    write_atomic(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::scene::tests::{distinct_colours, look, sample_scene};

    fn decode(bytes: &[u8]) -> (u16, u16, Vec<(u16, Vec<u8>)>) {
        let mut o = gif::DecodeOptions::new();
        o.set_color_output(gif::ColorOutput::RGBA);
        let mut d = o.read_info(std::io::Cursor::new(bytes)).expect("valid GIF");
        let (w, h) = (d.width(), d.height());
        let mut frames = Vec::new();
        while let Some(f) = d.read_next_frame().expect("valid frame") {
            frames.push((f.delay, f.buffer.to_vec()));
        }
        (w, h, frames)
    }

    #[test]
    fn gif_has_the_kept_frames_and_colours() {
        let scenes: Vec<Scene> = (0..10).map(|k| sample_scene(0.15 * k as f64)).collect();
        let opts = GifOptions {
            width_px: 200,
            every: 4,
            ..GifOptions::default()
        };
        let bytes = encode_gif(&scenes, &opts).unwrap();
        look("anim.gif", &bytes);
        let (w, h, frames) = decode(&bytes);
        assert_eq!((w, h), (200, 200));
        // Frames 0, 4, 8 and the last one (9).
        assert_eq!(frames.len(), 4);
        assert_eq!(frames[0].0, 8);
        assert_eq!(frames[3].0, 158, "last frame held");
        for (_, px) in &frames {
            assert_eq!(px.len(), 200 * 200 * 4);
            assert!(distinct_colours(px, 4) > 10);
        }
        // The robots move, so consecutive frames differ.
        assert_ne!(frames[0].1, frames[1].1);
    }

    #[test]
    fn gif_errors_and_file() {
        let none: Vec<Scene> = Vec::new();
        assert!(encode_gif(&none, &GifOptions::default()).is_err());
        let one = vec![sample_scene(0.3)];
        let bad = GifOptions {
            every: 0,
            ..GifOptions::default()
        };
        assert!(encode_gif(&one, &bad).is_err());
        let mut two = vec![sample_scene(0.3), sample_scene(0.4)];
        two[1].snapshot.arena_height = 3.0;
        assert!(encode_gif(&two, &GifOptions::default()).is_err());
        let dir = std::env::temp_dir().join(format!("forage-gif-{}", std::process::id()));
        let p = dir.join("a.gif");
        save_gif(&p, one, &GifOptions::default()).unwrap();
        let (w, _, frames) = decode(&std::fs::read(&p).unwrap());
        assert_eq!((w, frames.len()), (400, 1));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
