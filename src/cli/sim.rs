//! `forage sim`: a short scripted physics scene, drawn (see `crate::sim_demo`).
use crate::cli::common::EngineArg;
use crate::sim_demo::{load_world_config, run_demo};
use crate::stress::{run_stress, StressOptions};
use crate::task::NestConfig;
use anyhow::Result;
use clap::Args;
use forage_sim::WorldConfig;
use std::io::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `forage sim`.
#[derive(Args, Debug)]
pub struct SimArgs {
    /// Output folder for sim.png and sim.gif (created if missing).
    #[arg(long, required_unless_present = "stress")]
    pub out: Option<PathBuf>,
    /// Scenario TOML; its [world] table is the physical world (default: the paper's values).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Override the world engine (`world.physics.engine`): rapier (the reference)
    /// or fast (forage-sim's own engine for this scene, same model).
    #[arg(long, value_enum)]
    pub engine: Option<EngineArg>,
    /// Simulated seconds to run (the run stops early once the box is in the nest).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Seed of the sensor and actuator noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Width of the pictures in pixels (the GIF is at most 400 px wide).
    #[arg(long, default_value_t = 600)]
    pub width: u32,
    /// Instead of the scene: drive random wheel commands for --steps physics
    /// steps and check every step (finite numbers, everything inside the arena,
    /// no body through a wall or another, bounded energy); exit 1 on the first
    /// violation, naming its step, body and what.
    #[arg(long)]
    pub stress: bool,
    /// --stress: physics steps (1/60 s each by default).
    #[arg(long, default_value_t = StressOptions::default().steps, requires = "stress")]
    pub steps: u64,
    /// --stress: robots.
    #[arg(long, default_value_t = StressOptions::default().robots, requires = "stress")]
    pub robots: usize,
    /// --stress: boxes.
    #[arg(long, default_value_t = StressOptions::default().boxes, requires = "stress")]
    pub boxes: usize,
    /// --stress: overlap allowed between two bodies or a body and a wall (mm).
    #[arg(long, default_value_t = 1e3 * StressOptions::default().penetration_tolerance, requires = "stress")]
    pub tolerance_mm: f64,
}

/// Run `forage sim`.
pub fn run(a: SimArgs) -> Result<()> {
    let (mut cfg, nest) = match &a.config {
        Some(p) => load_world_config(p)?,
        None => (WorldConfig::default(), NestConfig::default()),
    };
    if let Some(e) = a.engine {
        cfg.physics.engine = e.into();
    }
    if a.stress {
        return run_stress_command(&cfg, &a);
    }
    let Some(out_dir) = &a.out else {
        anyhow::bail!("--out is required (or --stress)");
    };
    let wall = Instant::now();
    let d = run_demo(&cfg, &nest, a.seconds, a.seed, out_dir, a.width)?;
    let rep = &d.report;
    let (b0, b1) = (rep.box_start, rep.box_end);
    // writeln! rather than println!: a closed pipe (`| head`) is an error, not a panic.
    let mut out = std::io::stdout().lock();
    writeln!(out, "forage sim: 3 robots, scripted push, seed {}", a.seed)?;
    writeln!(
        out,
        "  simulated {:.1} s ({} physics steps of {:.4} s) in {:.3} s wall ({:.0} steps/s)",
        rep.sim_seconds,
        rep.steps,
        d.dt,
        rep.sim_wall,
        rep.steps as f64 / rep.sim_wall.max(1e-9)
    )?;
    writeln!(
        out,
        "  box: ({:.2}, {:.2}) → ({:.2}, {:.2}) m, moved {:.2} m; {}",
        b0.0,
        b0.1,
        b1.0,
        b1.1,
        (b1.0 - b0.0).hypot(b1.1 - b0.1),
        match rep.delivered_at {
            Some(t) => format!("in the nest at t = {t:.1} s"),
            None => "not in the nest".to_string(),
        }
    )?;
    for (i, d) in rep.travelled.iter().enumerate() {
        writeln!(out, "  robot {i}: travelled {d:.2} m")?;
    }
    writeln!(
        out,
        "  wrote {} and {} ({} frames); total wall time {:.2} s",
        d.png.display(),
        d.gif.display(),
        d.frames,
        wall.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// `forage sim --stress`: the checks live in `crate::stress`.
fn run_stress_command(cfg: &WorldConfig, a: &SimArgs) -> Result<()> {
    let o = StressOptions {
        steps: a.steps,
        robots: a.robots,
        boxes: a.boxes,
        seed: a.seed,
        penetration_tolerance: a.tolerance_mm / 1e3,
        ..StressOptions::default()
    };
    let pb = crate::progress::progress(o.steps, "stress");
    let wall = Instant::now();
    let result = run_stress(cfg, &o, &mut |k| pb.set_position(k));
    pb.finish_and_clear();
    let secs = wall.elapsed().as_secs_f64();
    let mut out = std::io::stdout().lock();
    match result {
        Ok(r) => {
            writeln!(
                out,
                "forage sim --stress: {} robots, {} boxes, seed {}, {} engine",
                o.robots,
                o.boxes,
                o.seed,
                cfg.physics.engine.name()
            )?;
            writeln!(
                out,
                "  {} physics steps ({:.0} simulated s) in {secs:.1} s wall ({:.0} steps/s), every step checked",
                r.steps,
                r.sim_seconds,
                r.steps as f64 / secs.max(1e-9)
            )?;
            writeln!(
                out,
                "  deepest overlap {:.3} mm ({}; tolerance {:.1} mm), bodies touching in {} steps",
                1e3 * r.max_penetration.0,
                if r.max_penetration.1.is_empty() {
                    "none"
                } else {
                    &r.max_penetration.1
                },
                1e3 * o.penetration_tolerance,
                r.contact_steps
            )?;
            writeln!(
                out,
                "  top speed {:.3} m/s; largest kinetic energy {:.1} % of its bound ({})",
                r.max_speed,
                100.0 * r.max_energy_ratio.0,
                r.max_energy_ratio.1
            )?;
            writeln!(out, "  no violation")?;
            Ok(())
        }
        Err(e) => anyhow::bail!("stress test failed after {secs:.1} s: {e}"),
    }
}
