//! `forage eval`: episodes of a trained policy under a setting.
use std::path::PathBuf;

use clap::Args;

use super::common::{inputs_json, EpisodesCsvArg, RunArgs, SettingArgs};
use crate::config::Config;
use crate::driver::{load_policy_or_shipped, Driver, MlpDriver};
use crate::episode::eval_seeds;
use crate::episode::Summary;
use crate::progress::run_episodes;
use crate::task::Foraging;

/// Arguments of `forage eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Policy file (JSON) written by `forage train` [default: policies/paper.json,
    /// or, where the current folder has no such file, the copy built into forage].
    #[arg(long)]
    pub policy: Option<PathBuf>,
    #[command(flatten)]
    pub episodes: EpisodeArgs,
}

/// What `eval` and `baseline` share: the setting, the episodes, the outputs.
#[derive(Args, Debug)]
pub struct EpisodeArgs {
    #[command(flatten)]
    pub setting: SettingArgs,
    #[command(flatten)]
    pub run: RunArgs,
    #[command(flatten)]
    pub csv: EpisodesCsvArg,
    /// Also write every episode's per-macro-step trace (poses, wheels, formation,
    /// slots, observation, action, reward case, LiDAR) to DIR/episode_NNNN.csv
    /// (columns: docs/TRACE.md); `forage render --from-trace FILE` draws one.
    #[arg(long, value_name = "DIR")]
    pub trace: Option<PathBuf>,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// The policy as reports name it, when a policy drives (set by `eval`, not a flag here).
    #[arg(skip)]
    pub policy: Option<String>,
}

/// Run `driver` on the episodes `a` asks for in `cfg`, write the CSV if asked,
/// and print `header` and the summary (or the summary as JSON).
pub fn evaluate<D>(
    a: &EpisodeArgs,
    cfg: &Config,
    driver: &D,
    what: &str,
    header: &[String],
) -> anyhow::Result<()>
where
    D: Driver + Clone + Send + Sync,
{
    let env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
    let seeds = eval_seeds(a.run.seed, a.run.episodes);
    let t0 = std::time::Instant::now();
    let stats = run_episodes(
        &env,
        driver,
        &seeds,
        a.run.threads,
        what,
        a.json,
        a.trace.as_deref(),
    )?;
    let s = Summary::of(&stats);
    a.csv.write(&stats)?;
    if a.json {
        let report = json_report(&s, a, cfg, what, t0.elapsed().as_secs_f64());
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        for line in header {
            println!("{line}");
        }
        let formation = cfg.swarm.follows_formation();
        print_summary(&s, formation, t0.elapsed().as_secs_f64());
    }
    Ok(())
}

/// The summary as JSON with what produced it under `inputs`, and null (not 0)
/// for a figure that does not exist (the failure distance when nothing failed,
/// the mean steps of wins when nothing succeeded).
fn json_report(
    s: &Summary,
    a: &EpisodeArgs,
    cfg: &Config,
    what: &str,
    wall: f64,
) -> serde_json::Value {
    // The summary itself writes null for the figures that do not exist.
    let mut v = serde_json::to_value(s).expect("a summary serialises");
    v["inputs"] = inputs_json(what, a.policy.as_deref(), &a.setting, cfg, &a.run, wall);
    v
}

/// Print a summary as the human-readable block `eval` and `baseline` share
/// (`formation`: whether the robots followed a U, whose lines are left out if not).
pub fn print_summary(s: &Summary, formation: bool, wall: f64) {
    println!("episodes           {}", s.episodes);
    let ci = s.success_ci95.map_or(String::new(), |[lo, hi]| {
        format!("  (95 % CI {:.1}–{:.1} %)", 100.0 * lo, 100.0 * hi)
    });
    println!(
        "success            {} / {} = {:.1} %{ci}",
        s.successes,
        s.episodes,
        100.0 * s.success_rate
    );
    // A figure that does not exist is a dash, not 0 (the JSON has null).
    if s.successes < s.episodes {
        println!(
            "failed: box–goal   {:.2} ± {:.2} cm (CV {:.2})",
            s.fail_distance_mean_cm, s.fail_distance_std_cm, s.cv
        );
    } else {
        println!("failed: box–goal   — (no episode failed)");
    }
    if s.successes > 0 {
        println!("mean steps (wins)  {:.1}", s.mean_success_steps);
    } else {
        println!("mean steps (wins)  — (no episode succeeded)");
    }
    println!("mean return        {:.1}", s.mean_return);
    println!(
        "reached the box    {:.1} % of episodes",
        100.0 * s.reached_box_rate
    );
    let c = &s.reward_cases;
    println!(
        "reward cases       approach {:.1} %, push {:.1} %, other {:.1} % of steps",
        100.0 * c.approach,
        100.0 * c.push,
        100.0 * c.other
    );
    let b = &s.behaviour;
    // End-to-end robots follow no U and the formation gets no output.
    if formation {
        println!(
            "box in the U       {:.1} % of steps, moving home {:.1} %",
            100.0 * b.box_in_u,
            100.0 * b.in_u_homeward
        );
        println!("outputs clipped    {:.1} % of steps", 100.0 * b.clipped);
    }
    let pct = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{:.1} %", 100.0 * v));
    let touch = b
        .first_touch_mean_deg
        .map_or("—".to_string(), |d| format!("{d:.0}°"));
    println!(
        "potential U        withheld {} of approach moves; first touch {} from the nest direction, {} from the far half",
        pct(b.withheld),
        touch,
        pct(b.first_touch_far)
    );
    let z = &s.safety;
    println!(
        "contacts           robot–robot {:.1} per episode ({:.1} s), robot–wall {:.1} ({:.1} s)",
        z.robot_contacts, z.robot_contact_s, z.wall_contacts, z.wall_contact_s
    );
    // A body's overlap with the wall (< 0.1 mm) prints as 0, not -0.0; the JSON keeps it.
    let cm = |v: Option<f64>| {
        v.map_or("—".to_string(), |v| {
            format!("{:.1} cm", (100.0 * v).max(0.0))
        })
    };
    println!(
        "near obstacles     closest to a wall {} (mean {}); peak speed {:.2} m/s (mean {:.2})",
        cm(z.min_wall_gap_m),
        cm(z.mean_min_wall_gap_m),
        z.peak_speed_near_mps,
        z.mean_peak_speed_near_mps
    );
    println!("wall time          {wall:.1} s");
}

/// The `setting` line of eval's and baseline's reports (the engine and the
/// lower layer only when they are not the default, so the default report reads
/// as before).
pub(crate) fn setting_line(cfg: &crate::config::Config) -> String {
    let engine = cfg.world.physics.engine;
    let layer = cfg.swarm.controller;
    format!(
        "setting            {} robots, box {} m / {} kg, {} box(es), {} steps{}{}{}",
        cfg.swarm.robots,
        cfg.world.boxes.size,
        cfg.world.boxes.mass,
        cfg.task.boxes,
        cfg.task.max_steps,
        if engine == forage_sim::PhysicsEngine::default() {
            String::new()
        } else {
            format!(", {} engine", engine.name())
        },
        match layer {
            crate::swarm::LowerLayer::Fuzzy => String::new(),
            crate::swarm::LowerLayer::GoToPoint => ", go-to-point robots (no fuzzy rules)".into(),
            crate::swarm::LowerLayer::EndToEnd =>
                ", end-to-end robots (no formation, no fuzzy rules)".into(),
        },
        if cfg.swarm.slots.is_formation() {
            ""
        } else {
            ", occlusion-rule slots (no formation)"
        }
    )
}

/// Run `forage eval`.
pub fn run(mut a: EvalArgs) -> anyhow::Result<()> {
    let cfg = a.episodes.setting.config()?;
    let (file, name) = load_policy_or_shipped(a.policy.as_deref())?;
    let driver = MlpDriver::from_file(&file)?;
    driver.check_config(&cfg, &name)?;
    let header = [format!("policy             {name}"), setting_line(&cfg)];
    a.episodes.policy = Some(name);
    evaluate(&a.episodes, &cfg, &driver, "eval", &header)
}
