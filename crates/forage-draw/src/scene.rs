//! Top-down pictures of a world (the paper's Figures 7 and 8): arena, nest, boxes, robots with
//! their headings, and optional overlays — trajectories, LiDAR beams, formation slots and pose,
//! targets, start marks and a label.
//!
//! Drawing is done with tiny-skia (anti-aliased, ~1 ms for a 500 px frame); the optional label is
//! drawn afterwards on the RGB buffer in the embedded font ([`crate::label`]).
use crate::image::{check_size, RgbImage};
pub use crate::label::draw_label;
use anyhow::{anyhow, bail, Result};
use forage_sim::Snapshot;
use std::f64::consts::PI;
use tiny_skia::{
    Color, FillRule, LineCap, LineJoin, Paint, PathBuilder, Pixmap, Rect, Stroke, StrokeDash,
    Transform,
};

/// A point in world coordinates (m).
pub type Point = (f64, f64);

/// One robot's LiDAR beams: where they start and where each one ended (hit or max range).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Beams {
    /// Beam origin (usually the robot centre), m.
    pub origin: Point,
    /// End point of each beam, m.
    pub ends: Vec<Point>,
}

/// The virtual U formation: pose, circle radius C and opening α (centred on the heading).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FormationMark {
    /// Centre x (m).
    pub x: f64,
    /// Centre y (m).
    pub y: f64,
    /// Heading (rad, CCW from +x); the opening faces this way.
    pub theta: f64,
    /// Circle radius C (m).
    pub radius: f64,
    /// Opening angle α (rad).
    pub alpha: f64,
}

/// Everything drawn in one top-down picture.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    /// The world at this instant.
    pub snapshot: Snapshot,
    /// The nest (centre x, y and radius, m), drawn under everything; the
    /// scenario's, so not part of the world's snapshot.
    pub nest: Option<(f64, f64, f64)>,
    /// Per-robot trajectories (polylines, m); trail i takes colour i of [`TRAIL_COLOURS`].
    pub trails: Vec<Vec<Point>>,
    /// LiDAR beams to draw (any number of robots).
    pub beams: Vec<Beams>,
    /// Formation slots (m), drawn as hollow circles.
    pub slots: Vec<Point>,
    /// The formation pose, drawn as a faint circle with its opening.
    pub formation: Option<FormationMark>,
    /// Target marks (m), drawn as crosses (e.g. the robots' rendezvous targets or the goal).
    pub targets: Vec<Point>,
    /// Start marks (m), drawn as white dots (the paper's Figure 8).
    pub starts: Vec<Point>,
    /// Text in the top-left corner (title, step, time).
    pub label: Option<String>,
}

impl Scene {
    /// A scene of a snapshot with no overlays.
    pub fn new(snapshot: Snapshot) -> Scene {
        Scene {
            snapshot,
            nest: None,
            trails: Vec::new(),
            beams: Vec::new(),
            slots: Vec::new(),
            formation: None,
            targets: Vec::new(),
            starts: Vec::new(),
            label: None,
        }
    }

    /// Set the label (builder style).
    pub fn with_label(mut self, label: impl Into<String>) -> Scene {
        self.label = Some(label.into());
        self
    }
}

/// How a scene is drawn (the content is in [`Scene`]).
#[derive(Clone, Debug, PartialEq)]
pub struct SceneOptions {
    /// Wall band drawn around the arena (m).
    pub wall_m: f64,
    /// Trail line width (px).
    pub trail_px: f32,
    /// Label font size (px); 0 = scaled to the picture width.
    pub font_px: f64,
}

impl Default for SceneOptions {
    fn default() -> Self {
        SceneOptions {
            wall_m: 0.06,
            trail_px: 2.0,
            font_px: 0.0,
        }
    }
}

/// Floor colour.
pub const FLOOR: [u8; 3] = [246, 246, 242];
/// Walls.
pub const WALL: [u8; 3] = [52, 52, 58];
/// Robots (red, as in the paper's Figure 7).
pub const ROBOT: [u8; 3] = [214, 39, 40];
/// Boxes (green).
pub const BOX: [u8; 3] = [44, 160, 44];
/// Nest (blue; drawn semi-transparent).
pub const NEST: [u8; 3] = [31, 100, 220];
/// Trail colours, one per robot (cycled); red and green are left out for the robots and boxes.
pub const TRAIL_COLOURS: [[u8; 3]; 8] = [
    [255, 127, 14],
    [148, 103, 189],
    [23, 190, 207],
    [140, 86, 75],
    [227, 119, 194],
    [188, 189, 34],
    [31, 60, 140],
    [127, 127, 127],
];

/// World → pixel mapping: y flips (world y up, image y down).
#[derive(Clone, Copy, Debug)]
struct View {
    scale: f64,
    ox: f64,
    oy: f64,
}

/// Pixel coordinates are kept within this many pixels of the picture: tiny-skia
/// panics on paths reaching 10¹⁷ px (a trace's robot far outside the arena,
/// found by the `trace_csv` fuzzer), and nothing that far off shows anyway.
const PX_LIMIT: f64 = 1e5;

impl View {
    fn px(&self, (x, y): Point) -> (f32, f32) {
        let lim = |v: f64| v.clamp(-PX_LIMIT, PX_LIMIT) as f32;
        (
            lim((x - self.ox) * self.scale),
            lim((self.oy - y) * self.scale),
        )
    }
    fn len(&self, l: f64) -> f32 {
        (l * self.scale).clamp(-PX_LIMIT, PX_LIMIT) as f32
    }
}

/// Picture height for a width, keeping the arena's aspect ratio.
pub fn scene_height(snapshot: &Snapshot, width_px: u32, opts: &SceneOptions) -> u32 {
    let w = snapshot.arena_width + 2.0 * opts.wall_m;
    let h = snapshot.arena_height + 2.0 * opts.wall_m;
    ((width_px as f64) * h / w).round().max(1.0) as u32
}

fn paint(c: [u8; 3], a: u8) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color_rgba8(c[0], c[1], c[2], a);
    p.anti_alias = true;
    p
}

fn stroke(width: f32) -> Stroke {
    Stroke {
        width,
        line_cap: LineCap::Round,
        line_join: LineJoin::Round,
        ..Stroke::default()
    }
}

fn finite(p: Point) -> bool {
    p.0.is_finite() && p.1.is_finite()
}

fn circle(
    pm: &mut Pixmap,
    v: &View,
    c: Point,
    r: f64,
    fill: Option<&Paint>,
    edge: Option<(&Paint, f32)>,
) {
    if !(finite(c) && r.is_finite() && r > 0.0) {
        return;
    }
    let (x, y) = v.px(c);
    let Some(path) = PathBuilder::from_circle(x, y, v.len(r).max(0.5)) else {
        return;
    };
    if let Some(f) = fill {
        pm.fill_path(&path, f, FillRule::Winding, Transform::identity(), None);
    }
    if let Some((p, w)) = edge {
        pm.stroke_path(&path, p, &stroke(w), Transform::identity(), None);
    }
}

fn polyline(pm: &mut Pixmap, v: &View, pts: &[Point], p: &Paint, s: &Stroke) {
    let mut pb = PathBuilder::with_capacity(pts.len(), pts.len());
    let mut open = false;
    for &q in pts {
        if !finite(q) {
            // A gap in the data breaks the line instead of dropping the whole trail.
            open = false;
            continue;
        }
        let (x, y) = v.px(q);
        if open {
            pb.line_to(x, y);
        } else {
            pb.move_to(x, y);
            open = true;
        }
    }
    if let Some(path) = pb.finish() {
        pm.stroke_path(&path, p, s, Transform::identity(), None);
    }
}

fn arc_points(c: Point, r: f64, a0: f64, a1: f64) -> Vec<Point> {
    let n = (((a1 - a0).abs() / (2.0 * PI)) * 96.0).ceil().max(2.0) as usize;
    (0..=n)
        .map(|i| {
            let a = a0 + (a1 - a0) * i as f64 / n as f64;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

fn validate(s: &Snapshot) -> Result<()> {
    let ok = |v: f64| v.is_finite() && v > 0.0;
    if !ok(s.arena_width) || !ok(s.arena_height) {
        bail!(
            "scene: arena size {}×{} m must be positive and finite",
            s.arena_width,
            s.arena_height
        );
    }
    Ok(())
}

/// Draw the scene without its label into a tiny-skia pixmap `width_px` wide.
pub fn render_pixmap(scene: &Scene, width_px: u32, opts: &SceneOptions) -> Result<Pixmap> {
    let s = &scene.snapshot;
    validate(s)?;
    if !(opts.wall_m.is_finite() && opts.wall_m >= 0.0) {
        bail!("scene: wall_m = {} must be ≥ 0", opts.wall_m);
    }
    let height_px = scene_height(s, width_px, opts);
    check_size(width_px, height_px, "scene")?;
    let mut pm = Pixmap::new(width_px, height_px)
        .ok_or_else(|| anyhow!("scene: cannot allocate {width_px}×{height_px} px"))?;
    let (hw, hh) = (s.arena_width / 2.0, s.arena_height / 2.0);
    let v = View {
        scale: width_px as f64 / (s.arena_width + 2.0 * opts.wall_m),
        ox: -hw - opts.wall_m,
        oy: hh + opts.wall_m,
    };
    let px_per_m = v.scale as f32;

    // Walls: the whole picture dark, then the floor.
    pm.fill(Color::from_rgba8(WALL[0], WALL[1], WALL[2], 255));
    let (fx0, fy0) = v.px((-hw, hh));
    let (fx1, fy1) = v.px((hw, -hh));
    if let Some(r) = Rect::from_ltrb(fx0, fy0, fx1, fy1) {
        pm.fill_rect(r, &paint(FLOOR, 255), Transform::identity(), None);
    }

    // Nest.
    if let Some((nx, ny, nr)) = scene.nest {
        circle(
            &mut pm,
            &v,
            (nx, ny),
            nr,
            Some(&paint(NEST, 80)),
            Some((&paint(NEST, 200), 1.5)),
        );
    }

    // Formation circle (faint, dashed), its opening and heading.
    if let Some(f) = scene.formation {
        if finite((f.x, f.y)) && f.radius.is_finite() && f.radius > 0.0 && f.theta.is_finite() {
            let alpha = if f.alpha.is_finite() {
                f.alpha.clamp(0.0, 2.0 * PI)
            } else {
                0.0
            };
            let faint = paint([90, 90, 110], 150);
            let mut st = stroke(1.2);
            st.dash = StrokeDash::new(vec![5.0, 4.0], 0.0);
            let c = (f.x, f.y);
            let arc = arc_points(
                c,
                f.radius,
                f.theta + alpha / 2.0,
                f.theta + 2.0 * PI - alpha / 2.0,
            );
            polyline(&mut pm, &v, &arc, &faint, &st);
            for a in [f.theta - alpha / 2.0, f.theta + alpha / 2.0] {
                let end = (c.0 + f.radius * a.cos(), c.1 + f.radius * a.sin());
                polyline(&mut pm, &v, &[c, end], &faint, &stroke(1.0));
            }
            let tip = (
                c.0 + 0.5 * f.radius * f.theta.cos(),
                c.1 + 0.5 * f.radius * f.theta.sin(),
            );
            polyline(
                &mut pm,
                &v,
                &[c, tip],
                &paint([90, 90, 110], 220),
                &stroke(2.0),
            );
            circle(
                &mut pm,
                &v,
                c,
                2.5 / v.scale,
                Some(&paint([90, 90, 110], 220)),
                None,
            );
        }
    }

    // Trails.
    for (i, t) in scene.trails.iter().enumerate() {
        let c = TRAIL_COLOURS[i % TRAIL_COLOURS.len()];
        polyline(&mut pm, &v, t, &paint(c, 220), &stroke(opts.trail_px));
    }

    // LiDAR beams.
    let beam = paint([255, 170, 0], 170);
    let hit = paint([200, 90, 0], 230);
    for b in &scene.beams {
        for &e in &b.ends {
            polyline(&mut pm, &v, &[b.origin, e], &beam, &stroke(1.0));
            circle(&mut pm, &v, e, 2.0 / v.scale, Some(&hit), None);
        }
    }

    // Boxes.
    for b in &s.boxes {
        if !(finite((b.x, b.y)) && b.theta.is_finite() && b.size.is_finite() && b.size > 0.0) {
            continue;
        }
        let h = b.size / 2.0;
        let (c, sn) = (b.theta.cos(), b.theta.sin());
        let mut pb = PathBuilder::new();
        for (k, (dx, dy)) in [(-h, -h), (h, -h), (h, h), (-h, h)].into_iter().enumerate() {
            let (x, y) = v.px((b.x + c * dx - sn * dy, b.y + sn * dx + c * dy));
            if k == 0 {
                pb.move_to(x, y)
            } else {
                pb.line_to(x, y)
            }
        }
        pb.close();
        if let Some(path) = pb.finish() {
            let a = if b.delivered { 70 } else { 255 };
            pm.fill_path(
                &path,
                &paint(BOX, a),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
            let mut st = stroke(1.5);
            st.line_join = LineJoin::Miter;
            pm.stroke_path(
                &path,
                &paint([20, 90, 20], a),
                &st,
                Transform::identity(),
                None,
            );
        }
    }

    // Formation slots.
    let slot_r = s.robots.first().map_or(0.1, |r| r.radius) * 0.7;
    let slot_p = paint([110, 40, 150], 230);
    for &p in &scene.slots {
        circle(&mut pm, &v, p, slot_r, None, Some((&slot_p, 1.5)));
    }

    // Targets: crosses.
    let tp = paint([200, 0, 160], 240);
    let arm = 5.0 / v.scale;
    for &(x, y) in &scene.targets {
        polyline(
            &mut pm,
            &v,
            &[(x - arm, y - arm), (x + arm, y + arm)],
            &tp,
            &stroke(2.0),
        );
        polyline(
            &mut pm,
            &v,
            &[(x - arm, y + arm), (x + arm, y - arm)],
            &tp,
            &stroke(2.0),
        );
    }

    // Start marks: white dots with a dark rim (the paper's Figure 8).
    for &p in &scene.starts {
        circle(
            &mut pm,
            &v,
            p,
            4.0 / v.scale,
            Some(&paint([255, 255, 255], 255)),
            Some((&paint([30, 30, 30], 255), 1.2)),
        );
    }

    // Robots: red discs with a dark heading line; the rim takes the trail colour when trails
    // are drawn, so each path can be matched to its robot.
    let body = paint(ROBOT, 255);
    let dark = paint([25, 25, 25], 255);
    for (i, r) in s.robots.iter().enumerate() {
        if !finite((r.x, r.y)) || !r.theta.is_finite() {
            continue;
        }
        let rim = if i < scene.trails.len() {
            (paint(TRAIL_COLOURS[i % TRAIL_COLOURS.len()], 255), 2.0)
        } else {
            (paint([90, 10, 10], 255), 1.2)
        };
        circle(
            &mut pm,
            &v,
            (r.x, r.y),
            r.radius,
            Some(&body),
            Some((&rim.0, rim.1)),
        );
        let tip = (
            r.x + r.radius * r.theta.cos(),
            r.y + r.radius * r.theta.sin(),
        );
        let w = (0.22 * r.radius as f32 * px_per_m).clamp(1.2, 4.0);
        polyline(&mut pm, &v, &[(r.x, r.y), tip], &dark, &stroke(w));
    }
    Ok(pm)
}

/// Copy an opaque pixmap into an RGB image (alpha is 255 everywhere, so premultiplied = straight).
pub fn pixmap_to_rgb(pm: &Pixmap) -> RgbImage {
    let mut data = Vec::with_capacity(pm.width() as usize * pm.height() as usize * 3);
    for p in pm.data().chunks_exact(4) {
        data.extend_from_slice(&p[..3]);
    }
    RgbImage {
        width: pm.width(),
        height: pm.height(),
        data,
    }
}

/// Draw the whole scene, label included, as an RGB image `width_px` wide.
pub fn render_rgb(scene: &Scene, width_px: u32, opts: &SceneOptions) -> Result<RgbImage> {
    let pm = render_pixmap(scene, width_px, opts)?;
    let mut img = pixmap_to_rgb(&pm);
    if let Some(text) = scene.label.as_deref().filter(|t| !t.is_empty()) {
        let font_px = if opts.font_px > 0.0 {
            opts.font_px
        } else {
            (width_px as f64 / 28.0).clamp(10.0, 32.0)
        };
        draw_label(&mut img, text, font_px);
    }
    Ok(img)
}
