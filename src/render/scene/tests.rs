use super::*;
use crate::render::io::RgbImage;
use forage_sim::{BoxShot, RobotShot, Snapshot};
use std::f64::consts::PI;

/// The renderer's world → pixel mapping (y flips), written out to check it from outside.
struct View {
    scale: f64,
    ox: f64,
    oy: f64,
}

impl View {
    fn px(&self, (x, y): Point) -> (f32, f32) {
        (
            ((x - self.ox) * self.scale) as f32,
            ((self.oy - y) * self.scale) as f32,
        )
    }
}

/// A paper-like scene: 5 m arena, nest in a corner, 3 robots, one box, all overlays.
pub(crate) fn sample_scene(t: f64) -> Scene {
    let robots: Vec<RobotShot> = (0..3)
        .map(|i| RobotShot {
            x: -1.8 + 0.25 * i as f64 + t,
            y: -1.8 + 0.8 * t,
            theta: 0.6 + 0.3 * i as f64,
            radius: 0.1,
        })
        .collect();
    let snap = Snapshot {
        time: t,
        arena_width: 5.0,
        arena_height: 5.0,
        robots: robots.clone(),
        boxes: vec![
            BoxShot {
                x: 1.0,
                y: 0.8,
                theta: 0.3,
                size: 0.2,
                delivered: false,
            },
            BoxShot {
                x: -1.7,
                y: -1.6,
                theta: 0.0,
                size: 0.2,
                delivered: true,
            },
        ],
    };
    let mut s = Scene::new(snap);
    s.nest = Some((-1.8, -1.8, 0.5));
    s.trails = (0..3)
        .map(|i| {
            (0..=20)
                .map(|k| {
                    let u = t * k as f64 / 20.0;
                    (
                        -1.8 + 0.25 * i as f64 + u,
                        -1.8 + 0.8 * u + 0.2 * (3.0 * u).sin(),
                    )
                })
                .collect()
        })
        .collect();
    s.starts = s.trails.iter().map(|t| t[0]).collect();
    let r0 = robots[0];
    s.beams = vec![Beams {
        origin: (r0.x, r0.y),
        ends: (0..13)
            .map(|k| {
                let a = r0.theta + (-105.0 + 17.5 * k as f64).to_radians();
                (r0.x + 1.5 * a.cos(), r0.y + 1.5 * a.sin())
            })
            .collect(),
    }];
    s.formation = Some(FormationMark {
        x: 0.6,
        y: 0.4,
        theta: 0.7,
        radius: 0.5,
        alpha: 1.2,
    });
    s.slots = vec![(0.2, 0.6), (0.3, 0.0), (0.9, -0.1)];
    s.targets = vec![(0.2, 0.6)];
    s.with_label(format!("step {:.0}", t * 100.0))
}

/// Decode a PNG; returns (width, height, RGBA-or-RGB bytes, channels).
pub(crate) fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>, usize) {
    let dec = png::Decoder::new(std::io::Cursor::new(bytes.to_vec()));
    let mut r = dec.read_info().expect("valid PNG header");
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).expect("valid PNG data");
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf, info.color_type.samples())
}

/// Number of distinct colours in interleaved pixels.
pub(crate) fn distinct_colours(data: &[u8], channels: usize) -> usize {
    let mut set = std::collections::HashSet::new();
    for p in data.chunks_exact(channels) {
        set.insert(p.to_vec());
    }
    set.len()
}

fn pixel(img: &RgbImage, v: &View, p: Point) -> [u8; 3] {
    let (x, y) = v.px(p);
    let i = (y as usize * img.width as usize + x as usize) * 3;
    [img.data[i], img.data[i + 1], img.data[i + 2]]
}

#[test]
fn png_is_valid_sized_and_colourful() {
    let s = sample_scene(1.2);
    let bytes = render_png(&s, 500).unwrap();
    let (w, h, data, ch) = decode_png(&bytes);
    assert_eq!((w, h), (500, 500));
    assert!(distinct_colours(&data, ch) > 50);
}

#[test]
fn colours_land_where_the_objects_are() {
    // Check the world→pixel mapping and y flip by sampling object centres.
    let mut s = sample_scene(0.0);
    s.trails.clear();
    s.beams.clear();
    s.slots.clear();
    s.targets.clear();
    s.starts.clear();
    s.formation = None;
    s.label = None;
    s.snapshot.robots = vec![RobotShot {
        x: 1.5,
        y: -1.5,
        theta: PI / 2.0,
        radius: 0.1,
    }];
    let opts = SceneOptions::default();
    let img = render_rgb(&s, 500, &opts).unwrap();
    let v = View {
        scale: 500.0 / (5.0 + 2.0 * opts.wall_m),
        ox: -2.5 - opts.wall_m,
        oy: 2.5 + opts.wall_m,
    };
    assert_eq!(pixel(&img, &v, (1.0, 0.8)), BOX, "box centre");
    // Robot: below its centre (heading points up, so the line is above).
    assert_eq!(pixel(&img, &v, (1.5, -1.55)), ROBOT, "robot body");
    let nest = pixel(&img, &v, (-1.8, -1.8));
    assert!(nest[2] > nest[0] + 40, "nest is blue-ish: {nest:?}");
    assert_eq!(pixel(&img, &v, (2.52, 0.0)), WALL, "wall band");
    assert_eq!(pixel(&img, &v, (0.0, 2.0)), FLOOR, "floor");
    // The y flip: the robot at y = -1.5 is in the lower half of the image.
    assert!(v.px((1.5, -1.5)).1 > 250.0);
}

#[test]
fn aspect_ratio_and_bad_input() {
    let mut s = sample_scene(0.5);
    s.snapshot.arena_height = 2.5;
    let img = render_rgb(&s, 400, &SceneOptions::default()).unwrap();
    assert_eq!(img.width, 400);
    // (2.5 + 2·0.06) / (5 + 2·0.06) of the width.
    assert_eq!(img.height, 205);
    s.snapshot.arena_width = f64::NAN;
    assert!(render_png(&s, 400).is_err());
    let s = sample_scene(0.5);
    assert!(render_png(&s, 3).is_err());
    // Non-finite overlay points are skipped, not a panic.
    let mut s = sample_scene(0.5);
    s.trails[0].push((f64::NAN, 1.0));
    s.snapshot.robots[0].x = f64::INFINITY;
    assert!(render_png(&s, 200).is_ok());
}

#[test]
fn frame_is_fast() {
    let s = sample_scene(1.0);
    let opts = SceneOptions::default();
    let t0 = std::time::Instant::now();
    let n = 50;
    for _ in 0..n {
        render_pixmap(&s, 500, &opts).unwrap();
    }
    let per = t0.elapsed().as_secs_f64() / n as f64;
    let t1 = std::time::Instant::now();
    for _ in 0..10 {
        render_png(&s, 500).unwrap();
    }
    eprintln!(
        "scene 500 px: raster {:.3} ms/frame, with label + PNG encoding {:.3} ms",
        per * 1e3,
        t1.elapsed().as_secs_f64() / 10.0 * 1e3
    );
    // Generous bound for a shared 2-core machine; the target is ~1 ms.
    assert!(per < 0.05, "{per} s per frame");
}

/// With FORAGE_RENDER_OUT=DIR, tests also leave their pictures there for a human to look at.
pub(crate) fn look(name: &str, bytes: &[u8]) {
    if let Some(dir) = std::env::var_os("FORAGE_RENDER_OUT") {
        crate::render::io::write_atomic(&Path::new(&dir).join(name), bytes).unwrap();
    }
}

#[test]
fn save_png_writes_the_file() {
    look("scene.png", &render_png(&sample_scene(1.2), 500).unwrap());
    let dir = std::env::temp_dir().join(format!("forage-scene-{}", std::process::id()));
    let p = dir.join("scene.png");
    save_png(&sample_scene(1.0), &p, 300).unwrap();
    let (w, _, _, _) = decode_png(&std::fs::read(&p).unwrap());
    assert_eq!(w, 300);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The caption as the root crate drew it before forage-draw (plotters' text on
/// its bitmap backend), kept as the reference forage-draw's label must match.
fn plotters_label(img: &mut RgbImage, text: &str, font_px: f64) {
    use plotters::prelude::*;
    crate::render::register_fonts();
    let (w, h) = (img.width, img.height);
    let root = BitMapBackend::with_buffer(&mut img.data, (w, h)).into_drawing_area();
    let font = ("sans-serif", font_px).into_font().color(&BLACK);
    let (tw, th) = root.estimate_text_size(text, &font).unwrap();
    let pad = (font_px * 0.3).round() as i32;
    let (x0, y0) = ((font_px * 0.6) as i32, (font_px * 0.6) as i32);
    root.draw(&Rectangle::new(
        [
            (x0 - pad, y0 - pad),
            (x0 + tw as i32 + pad, y0 + th as i32 + pad),
        ],
        WHITE.mix(0.8).filled(),
    ))
    .unwrap();
    root.draw(&Text::new(text.to_string(), (x0, y0), font))
        .unwrap();
    root.present().unwrap();
}

#[test]
fn label_is_plotters_label() {
    // forage-draw draws the caption without plotters (so the Python package
    // links none); every pixel must be what plotters drew, on a plain floor and
    // on a busy scene, at the sizes the commands use and odd ones, with
    // kerning pairs, digits, punctuation and a glyph-less space.
    let mut s = sample_scene(1.2);
    s.label = None;
    let busy = render_rgb(&s, 320, &SceneOptions::default()).unwrap();
    let plain = RgbImage::new(200, 90, FLOOR);
    for base in [&busy, &plain] {
        for text in [
            "step 120",
            "paper.json  step 700  t = 467 s",
            "AVWAY To, 1.5 ×",
            "",
        ] {
            for font_px in [10.0, 14.2857, 17.857142857142858, 25.0, 32.0] {
                let (mut ours, mut theirs) = (base.clone(), base.clone());
                draw_label(&mut ours, text, font_px);
                plotters_label(&mut theirs, text, font_px);
                assert!(ours == theirs, "label {text:?} at {font_px} px differs");
            }
        }
    }
}
