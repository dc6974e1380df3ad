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
    let t0 = std::time::Instant::now();
    let bytes = encode_gif(&scenes, &opts).unwrap();
    eprintln!(
        "gif: 4 frames of 200 px in {:.1} ms",
        t0.elapsed().as_secs_f64() * 1e3
    );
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
    if let Some(dir) = std::env::var_os("FORAGE_RENDER_OUT") {
        // One decoded frame as PNG, to look at the quantised colours.
        let png = crate::render::io::encode_png(200, 200, png::ColorType::Rgba, &frames[2].1);
        look("anim_frame.png", &png.unwrap());
        let _ = dir;
    }
    // The scene's own colours survive quantisation exactly (the green box is a few dozen
    // pixels among 40,000).
    let has = |px: &[u8], c: [u8; 3]| px.chunks_exact(4).filter(|p| p[..3] == c).count();
    assert!(has(&frames[2].1, crate::render::scene::BOX) > 10);
    assert!(has(&frames[2].1, crate::render::scene::ROBOT) > 10);
    assert!(scene_palette().len() <= 256);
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
    let nq = GifOptions {
        quantise: Quantise::NeuQuant { speed: 10 },
        width_px: 120,
        ..GifOptions::default()
    };
    let (_, _, f) = decode(&encode_gif(&one, &nq).unwrap());
    assert_eq!(f.len(), 1);
    let bad = GifOptions {
        quantise: Quantise::NeuQuant { speed: 0 },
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
