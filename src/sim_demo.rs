//! `forage sim`'s scene: a short scripted run, no fuzzy controllers and no
//! learning — three robots leave the nest, drive round a box to its far side and
//! push it home with hand-written go-to-point commands. It shows that the physics
//! can push, and draws the result (`sim.png`: final state with paths and one
//! robot's LiDAR beams; `sim.gif`: the whole run).
use crate::render::anim::{save_gif, GifOptions};
use crate::render::scene::{Beams, Scene};
use crate::swarm::wrap_angle;
use crate::task::NestConfig;
use anyhow::{bail, Context, Result};
use forage_sim::{lidar::beam_offsets, BoxId, Pose, RobotId, World, WorldConfig};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Read the `[world]` table and the nest (`[task.nest]`, or an old file's `[world.nest]`) of a
/// TOML file. A file holding only `[world]` without a nest goes straight to the sim crate's
/// loader (errors keep their line numbers); otherwise the `[world]` table is taken out first and
/// the other tables are left to their own commands.
pub fn load_world_config(path: &Path) -> Result<(WorldConfig, NestConfig)> {
    let name = path.display().to_string();
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read config {name}"))?;
    let mut table: toml::Table =
        toml::from_str(&text).with_context(|| format!("{name}: not valid TOML"))?;
    let old = table
        .get_mut("world")
        .and_then(toml::Value::as_table_mut)
        .and_then(|w| w.remove("nest"));
    let new = table.get("task").and_then(|t| t.get("nest")).cloned();
    let nest = match (old, new) {
        (Some(_), Some(_)) => {
            bail!("{name}: the nest is given as [world.nest] and as [task.nest]: keep [task.nest]")
        }
        (Some(n), None) | (None, Some(n)) => n
            .try_into::<NestConfig>()
            .with_context(|| format!("{name}: invalid task.nest"))?,
        (None, None) => NestConfig::default(),
    };
    let world = if table.keys().all(|k| k == "world") && nest == NestConfig::default() {
        WorldConfig::from_toml_str(&text, &name)?
    } else {
        let mut only = toml::Table::new();
        if let Some(w) = table.get("world") {
            only.insert("world".into(), w.clone());
        }
        let world_text = toml::to_string(&only).context("re-encoding the [world] table")?;
        WorldConfig::from_toml_str(&world_text, &name)?
    };
    nest.validate(&world.arena).with_context(|| name.clone())?;
    Ok((world, nest))
}

/// One polyline (m) per robot, sampled every 0.1 s of sim time.
pub type Trails = Vec<Vec<(f64, f64)>>;

/// What the scripted run did.
#[derive(Clone, Debug, PartialEq)]
pub struct SimReport {
    /// Simulated seconds.
    pub sim_seconds: f64,
    /// Physics steps taken.
    pub steps: u64,
    /// Box start and end positions (m).
    pub box_start: (f64, f64),
    /// Box end position (m).
    pub box_end: (f64, f64),
    /// Sim time at which the box entered the nest, if it did.
    pub delivered_at: Option<f64>,
    /// Path length of each robot (m).
    pub travelled: Vec<f64>,
    /// Wall-clock seconds of the simulation alone (no drawing; filled in by the caller).
    pub sim_wall: f64,
}

/// Go-to-point command: turn toward the target, slow down near it and when facing away.
fn goto(p: Pose, t: (f64, f64), vmax: f64) -> (f64, f64) {
    let (dx, dy) = (t.0 - p.x, t.1 - p.y);
    let d = dx.hypot(dy);
    let err = wrap_angle(dy.atan2(dx) - p.theta);
    let vrot = (3.0 * err).clamp(-3.0, 3.0);
    let vtrans = vmax * err.cos().max(0.0).powi(2) * (d / 0.25).min(1.0);
    (vtrans, vrot)
}

/// Where the script puts the box: 1.4 m from the nest, away from the walls.
fn box_start(cfg: &WorldConfig, nest: &NestConfig) -> (f64, f64) {
    let (nx, ny) = nest.centre();
    // Point towards the arena centre's larger free side so the box never starts in a wall.
    let dir = if nx.abs() < 1e-9 && ny.abs() < 1e-9 {
        (0.8f64, 0.6f64)
    } else {
        let l = nx.hypot(ny);
        (-nx / l, -ny / l)
    };
    let reach = 1.4f64
        .min(0.5 * cfg.arena.width - 0.5)
        .min(0.5 * cfg.arena.height - 0.5)
        .max(nest.radius + 0.4);
    (nx + reach * dir.0, ny + reach * dir.1)
}

/// Run the scripted scene; `frame` is called every `frame_every` seconds of sim time.
pub fn run_script(
    cfg: &WorldConfig,
    nest: &NestConfig,
    seconds: f64,
    seed: u64,
    frame_every: f64,
    mut frame: impl FnMut(&World, &[Vec<(f64, f64)>]),
) -> Result<(World, Trails, SimReport)> {
    if !(seconds.is_finite() && seconds > 0.0 && seconds <= 3600.0) {
        bail!("--seconds {seconds}: must be in (0, 3600]");
    }
    cfg.validate()?;
    nest.validate(&cfg.arena)?;
    let mut w = World::new(cfg);
    let (nx, ny) = nest.centre();
    let b0 = box_start(cfg, nest);
    let bid: BoxId = w.add_box(Pose::new(b0.0, b0.1, 0.3), cfg.boxes.size, cfg.boxes.mass);
    // u: from the nest to the box (pushing goes along −u); n: its left normal.
    let ul = (b0.0 - nx).hypot(b0.1 - ny);
    let u = ((b0.0 - nx) / ul, (b0.1 - ny) / ul);
    let n = (-u.1, u.0);
    let r = cfg.robot.radius;
    let spacing = 2.0 * r + 0.02;
    let ids: Vec<RobotId> = (0..3)
        .map(|i| {
            let lat = (i as f64 - 1.0) * spacing;
            let p = (nx + lat * n.0, ny + lat * n.1);
            w.add_robot(Pose::new(p.0, p.1, u.1.atan2(u.0)))
        })
        .collect();
    w.reseed(seed);
    let vmax = cfg.robot.max_wheel_speed;
    let half = 0.5 * cfg.boxes.size;
    // Per robot: side waypoint (clear of the box), then the staging point behind it.
    let side = [-1.0, 1.0, 1.0];
    let mut phase = [0usize; 3];
    let mut trails: Trails = ids
        .iter()
        .map(|&id| {
            let p = w.robot_pose(id);
            vec![(p.x, p.y)]
        })
        .collect();
    let mut travelled = vec![0.0; 3];
    let mut delivered_at = None;
    let n_steps = (seconds / w.dt()).round().max(1.0) as u64;
    let trail_every = ((0.1 / w.dt()).round() as u64).max(1);
    let frame_steps = ((frame_every / w.dt()).round() as u64).max(1);
    let mut prev: Vec<(f64, f64)> = trails.iter().map(|t| t[0]).collect();
    frame(&w, &trails);
    for step in 1..=n_steps {
        let bp = w.box_pose(bid);
        for (i, &id) in ids.iter().enumerate() {
            let p = w.robot_pose(id);
            let lat = (i as f64 - 1.0) * spacing;
            // Round the box at a safe distance (the outer robot wider, so the two on one side
            // do not meet), then line up just behind it, abreast.
            let d_side = half + 2.5 * r + if i == 2 { 2.5 * r } else { 0.0 };
            let behind = half + r + 0.3;
            let wp = [
                (b0.0 + side[i] * d_side * n.0, b0.1 + side[i] * d_side * n.1),
                (
                    b0.0 + behind * u.0 + side[i] * d_side * n.0,
                    b0.1 + behind * u.1 + side[i] * d_side * n.1,
                ),
                (
                    bp.x + (half + r + 0.05) * u.0 + lat * n.0,
                    bp.y + (half + r + 0.05) * u.1 + lat * n.1,
                ),
            ];
            let cmd = if delivered_at.is_some() {
                (0.0, 0.0)
            } else if phase[i] < wp.len() {
                let t = wp[phase[i]];
                if (t.0 - p.x).hypot(t.1 - p.y) < 0.08 {
                    phase[i] += 1;
                }
                goto(p, t, vmax)
            } else if phase.iter().all(|&k| k >= wp.len()) {
                // All behind the box: aim through it at the nest along the *current*
                // box→nest line, so the push follows a box that slides or turns. A robot that
                // has slipped off to the side goes back behind the box first.
                let (ex, ey) = (bp.x - nx, bp.y - ny);
                let el = ex.hypot(ey).max(1e-9);
                let (uc, nc) = ((ex / el, ey / el), (-ey / el, ex / el));
                let (rx, ry) = (p.x - bp.x, p.y - bp.y);
                let along = rx * uc.0 + ry * uc.1;
                let t = if along < half + 0.5 * r {
                    let back = half + r + 0.15;
                    (
                        bp.x + back * uc.0 + lat * nc.0,
                        bp.y + back * uc.1 + lat * nc.1,
                    )
                } else {
                    (
                        bp.x - 0.4 * uc.0 + 0.4 * lat * nc.0,
                        bp.y - 0.4 * uc.1 + 0.4 * lat * nc.1,
                    )
                };
                goto(p, t, vmax)
            } else {
                // Wait at the staging point, facing the nest, for the others.
                let face = wrap_angle((-u.1).atan2(-u.0) - p.theta);
                (0.0, (2.0 * face).clamp(-2.0, 2.0))
            };
            w.set_command(id, cmd.0, cmd.1);
        }
        w.step();
        for (i, &id) in ids.iter().enumerate() {
            let p = w.robot_pose(id);
            travelled[i] += (p.x - prev[i].0).hypot(p.y - prev[i].1);
            prev[i] = (p.x, p.y);
            if step % trail_every == 0 || step == n_steps {
                trails[i].push((p.x, p.y));
            }
        }
        let bp = w.box_pose(bid);
        if delivered_at.is_none() && nest.contains(bp.x, bp.y) {
            delivered_at = Some(w.time());
        }
        if step % frame_steps == 0 || step == n_steps {
            frame(&w, &trails);
        }
        // Stop a few seconds after delivery so the picture shows the box at rest.
        if delivered_at.is_some_and(|t| w.time() > t + 2.0) {
            frame(&w, &trails);
            break;
        }
    }
    let bp = w.box_pose(bid);
    let report = SimReport {
        sim_seconds: w.time(),
        steps: w.steps(),
        box_start: b0,
        box_end: (bp.x, bp.y),
        delivered_at,
        travelled,
        sim_wall: 0.0,
    };
    Ok((w, trails, report))
}

fn scene_of(w: &World, nest: &NestConfig, trails: &[Vec<(f64, f64)>], label: String) -> Scene {
    let mut s = Scene::new(w.snapshot());
    s.nest = Some((nest.x, nest.y, nest.radius));
    s.trails = trails.to_vec();
    s.starts = trails.iter().filter_map(|t| t.first().copied()).collect();
    s.label = Some(label);
    s
}

/// What `forage sim` made.
pub struct Demo {
    /// What the scripted run did.
    pub report: SimReport,
    /// The physics step (s).
    pub dt: f64,
    /// The final picture.
    pub png: PathBuf,
    /// The animation.
    pub gif: PathBuf,
    /// Frames in the animation.
    pub frames: usize,
}

/// Run the scripted scene for `seconds` and draw `sim.png` and `sim.gif`
/// (`width` px; the GIF at most 400) into `out`.
pub fn run_demo(
    cfg: &WorldConfig,
    nest: &NestConfig,
    seconds: f64,
    seed: u64,
    out: &Path,
    width: u32,
) -> Result<Demo> {
    let mut frames: Vec<Scene> = Vec::new();
    let mut sim_only = 0.0;
    let mut last = Instant::now();
    let (mut w, trails, mut rep) = run_script(cfg, nest, seconds, seed, 0.5, |w, t| {
        sim_only += last.elapsed().as_secs_f64();
        frames.push(scene_of(w, nest, t, format!("t = {:.1} s", w.time())));
        last = Instant::now();
    })?;
    rep.sim_wall = sim_only;

    // Final picture: paths plus robot 0's LiDAR beams (exact ranges, for a clean picture).
    let mut fin = scene_of(&w, nest, &trails, format!("t = {:.1} s (final)", w.time()));
    let id = RobotId(0);
    let p = w.robot_pose(id);
    let mut ranges = vec![0.0; w.n_beams()];
    w.scan_exact(id, &mut ranges);
    let ends = beam_offsets(&cfg.lidar)
        .iter()
        .zip(&ranges)
        .map(|(off, r)| {
            (
                p.x + r * (p.theta + off).cos(),
                p.y + r * (p.theta + off).sin(),
            )
        })
        .collect();
    fin.beams = vec![Beams {
        origin: (p.x, p.y),
        ends,
    }];
    let png = out.join("sim.png");
    crate::render::scene::save_png(&fin, &png, width)?;
    let gif = out.join("sim.gif");
    let opts = GifOptions {
        width_px: width.min(400),
        delay_ms: 100,
        ..GifOptions::default()
    };
    save_gif(&gif, &frames, &opts)?;
    Ok(Demo {
        report: rep,
        dt: w.dt(),
        png,
        gif,
        frames: frames.len(),
    })
}

#[cfg(test)]
mod tests;
