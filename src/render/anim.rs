//! Animated GIFs of a sequence of scenes (an episode), written atomically.
use super::io::write_atomic;
use super::scene::{render_rgb, Scene, SceneOptions};
use anyhow::{bail, Context, Result};
use std::borrow::Borrow;
use std::path::Path;

/// How frames are reduced to GIF's 256 colours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantise {
    /// One fixed palette for every frame, built from the scene colours, their anti-aliasing
    /// blends with the floor, a grey ramp and a coarse colour cube: small objects (a green box
    /// among thousands of floor pixels) keep their exact colours and frames do not flicker.
    SceneColours,
    /// NeuQuant per frame (the gif crate's `from_rgba_speed`), speed 1..=30; for pictures
    /// whose colours are not the scene's.
    NeuQuant {
        /// 1 = best, 30 = fastest.
        speed: i32,
    },
}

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
    /// Colour reduction.
    pub quantise: Quantise,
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
            quantise: Quantise::SceneColours,
            repeat: true,
            scene: SceneOptions::default(),
        }
    }
}

fn centis(ms: u32) -> u16 {
    // Browsers treat delays below 2 cs as 10 cs, so 2 cs is the useful minimum.
    ((ms.saturating_add(5)) / 10).clamp(2, u16::MAX as u32) as u16
}

/// The fixed palette of [`Quantise::SceneColours`] (at most 256 RGB entries).
pub fn scene_palette() -> Vec<[u8; 3]> {
    use super::scene::{BOX, FLOOR, NEST, ROBOT, TRAIL_COLOURS, WALL};
    let mut base: Vec<[u8; 3]> = vec![
        FLOOR,
        WALL,
        ROBOT,
        BOX,
        NEST,
        [255, 170, 0],
        [200, 90, 0],
        [110, 40, 150],
        [200, 0, 160],
        [90, 90, 110],
        [90, 10, 10],
        [20, 90, 20],
        [25, 25, 25],
    ];
    base.extend_from_slice(&TRAIL_COLOURS);
    let mix = |a: [u8; 3], b: [u8; 3], t: f64| -> [u8; 3] {
        let m = |x: u8, y: u8| (x as f64 * (1.0 - t) + y as f64 * t).round() as u8;
        [m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2])]
    };
    let mut pal: Vec<[u8; 3]> = Vec::with_capacity(256);
    let push = |c: [u8; 3], pal: &mut Vec<[u8; 3]>| {
        if !pal.contains(&c) && pal.len() < 256 {
            pal.push(c);
        }
    };
    // Exact colours, then their edges against the floor, then against each other's neighbours
    // that matter most: robot on nest, box on nest.
    for &c in &base {
        push(c, &mut pal);
    }
    for &c in &base {
        for t in [0.2, 0.4, 0.6, 0.8] {
            push(mix(FLOOR, c, t), &mut pal);
        }
    }
    let nest_on_floor = mix(FLOOR, NEST, 80.0 / 255.0);
    for &c in &[nest_on_floor, mix(nest_on_floor, BOX, 70.0 / 255.0)] {
        push(c, &mut pal);
    }
    for &c in &[ROBOT, BOX, [25, 25, 25], WALL] {
        for t in [0.33, 0.66] {
            push(mix(nest_on_floor, c, t), &mut pal);
        }
    }
    for g in 0..24u32 {
        let v = (g * 255 / 23) as u8;
        push([v, v, v], &mut pal);
    }
    // Whatever is left: a coarse colour cube, for anything else drawn on a scene.
    for r in 0..5u32 {
        for g in 0..5u32 {
            for b in 0..5u32 {
                push(
                    [
                        (r * 255 / 4) as u8,
                        (g * 255 / 4) as u8,
                        (b * 255 / 4) as u8,
                    ],
                    &mut pal,
                );
            }
        }
    }
    pal
}

/// Map RGB pixels to their nearest palette entries (weighted RGB distance), caching repeats.
fn index_pixels(
    rgb: &[u8],
    pal: &[[u8; 3]],
    cache: &mut std::collections::HashMap<[u8; 3], u8>,
) -> Vec<u8> {
    rgb.chunks_exact(3)
        .map(|p| {
            let c = [p[0], p[1], p[2]];
            *cache.entry(c).or_insert_with(|| {
                let d = |q: &[u8; 3]| {
                    let e = |k: usize, w: i32| w * (c[k] as i32 - q[k] as i32).pow(2);
                    e(0, 3) + e(1, 4) + e(2, 2)
                };
                // The palette has ≤ 256 entries, so the index fits in a u8.
                pal.iter()
                    .enumerate()
                    .min_by_key(|(_, q)| d(q))
                    .map_or(0, |(i, _)| i as u8)
            })
        })
        .collect()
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
    if let Quantise::NeuQuant { speed } = opts.quantise {
        if !(1..=30).contains(&speed) {
            bail!("gif: NeuQuant speed = {speed} must be in 1..=30");
        }
    }
    let pal = scene_palette();
    let pal_bytes: Vec<u8> = pal.iter().flatten().copied().collect();
    let mut cache = std::collections::HashMap::new();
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
    let mut make = |scene: &Scene, size: &mut (u16, u16)| -> Result<gif::Frame<'static>> {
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
        let mut f = match opts.quantise {
            Quantise::SceneColours => {
                let idx = index_pixels(&img.data, &pal, &mut cache);
                gif::Frame::from_indexed_pixels(w, h, idx, None)
            }
            Quantise::NeuQuant { speed } => {
                let mut rgba = img.to_rgba();
                gif::Frame::from_rgba_speed(w, h, &mut rgba, speed)
            }
        };
        f.delay = delay;
        Ok(f)
    };
    let global: &[u8] = match opts.quantise {
        Quantise::SceneColours => &pal_bytes,
        Quantise::NeuQuant { .. } => &[],
    };
    for (i, item) in frames.into_iter().enumerate() {
        let scene = item.borrow();
        if i % opts.every == 0 {
            let f = make(scene, &mut size)?;
            let e = match enc.as_mut() {
                Some(e) => e,
                None => {
                    let mut e = gif::Encoder::new(Vec::new(), size.0, size.1, global)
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
    last.delay = centis(opts.delay_ms.saturating_add(opts.hold_last_ms));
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
mod tests;
