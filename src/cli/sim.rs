//! `forage sim`: a short scripted physics scene, drawn (see `crate::sim_demo`).
use crate::sim_demo::{load_world_config, run_demo};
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
    #[arg(long)]
    pub out: PathBuf,
    /// Scenario TOML; its [world] table is the physical world (default: the paper's values).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Simulated seconds to run (the run stops early once the box is in the nest).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Seed of the sensor and actuator noise.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Width of the pictures in pixels (the GIF is at most 400 px wide).
    #[arg(long, default_value_t = 600)]
    pub width: u32,
}

/// Run `forage sim`.
pub fn run(a: SimArgs) -> Result<()> {
    let cfg = match &a.config {
        Some(p) => load_world_config(p)?,
        None => WorldConfig::default(),
    };
    let wall = Instant::now();
    let d = run_demo(&cfg, a.seconds, a.seed, &a.out, a.width)?;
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
