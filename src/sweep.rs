//! Sweeps over one setting (box mass, box size, swarm size): the paper's Tables 2–4.
//!
//! A sweep runs the same driver under one config per value; every row gets its own
//! evaluation seeds (`episode_seed(Eval, seed, row + 1, i)`, so no row shares
//! episodes with another row or with `forage eval`, which uses group 0). The
//! paper's published figures are constants here, in our units (kg, m, robots),
//! so that tables and charts can put them beside ours.
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::driver::{Driver, MlpDriver, ScriptedDriver};
use crate::episode::{episode_seed, run_many, SeedDomain, Summary};
use crate::render::charts::{grouped_bar_chart, BarChart, BarGroup};
use crate::setting::Setting;
use crate::task::foraging::Foraging;
use forage_env::csv_fields::{display, display_opt, to_csv};

/// One row of a table of the paper: the setting (our units) and its published figures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PaperRow {
    /// The swept value in our units (kg, m or robots).
    pub value: f64,
    /// "Correct executions" (%).
    pub success_pct: f64,
    /// Failed episodes' box–goal distance, mean (cm).
    pub fail_mean_cm: f64,
    /// Failed episodes' box–goal distance, standard deviation (cm).
    pub fail_std_cm: f64,
    /// Coefficient of variation std/mean × 100; only Table 4 publishes it.
    pub cv: Option<f64>,
}

const fn pr(value: f64, success_pct: f64, fail_mean_cm: f64, fail_std_cm: f64) -> PaperRow {
    PaperRow {
        value,
        success_pct,
        fail_mean_cm,
        fail_std_cm,
        cv: None,
    }
}

const fn pr_cv(value: f64, s: f64, m: f64, sd: f64, cv: f64) -> PaperRow {
    PaperRow {
        value,
        success_pct: s,
        fail_mean_cm: m,
        fail_std_cm: sd,
        cv: Some(cv),
    }
}

/// The paper's Table 2 (box mass; the paper's 500–2000 g as kg), 100 episodes per row.
pub const PAPER_TABLE2_BOX_MASS: [PaperRow; 4] = [
    pr(0.5, 81.0, 236.92, 90.78),
    pr(1.0, 80.0, 182.13, 80.15),
    pr(1.5, 83.0, 171.59, 90.75),
    pr(2.0, 85.0, 193.76, 82.59),
];

/// The paper's Table 3 (square box side; the paper's 10–40 cm as m), 100 episodes per row.
pub const PAPER_TABLE3_BOX_SIZE: [PaperRow; 4] = [
    pr(0.1, 70.0, 264.94, 147.51),
    pr(0.2, 80.0, 182.13, 80.15),
    pr(0.3, 68.0, 182.12, 85.18),
    pr(0.4, 29.0, 167.12, 65.69),
];

/// The paper's Table 4 (number of robots), 100 episodes per row, with its CV column.
pub const PAPER_TABLE4_ROBOTS: [PaperRow; 9] = [
    pr_cv(2.0, 65.0, 173.68, 75.54, 43.49),
    pr_cv(3.0, 80.0, 182.13, 80.15, 44.00),
    pr_cv(4.0, 83.0, 192.22, 113.61, 59.10),
    pr_cv(5.0, 67.0, 221.05, 114.64, 51.86),
    pr_cv(6.0, 64.0, 216.78, 125.35, 57.82),
    pr_cv(7.0, 59.0, 223.71, 130.62, 58.38),
    pr_cv(8.0, 40.0, 236.16, 123.38, 52.24),
    pr_cv(9.0, 30.0, 258.02, 137.79, 53.40),
    pr_cv(10.0, 37.0, 241.39, 134.42, 55.68),
];

/// The setting a sweep varies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum Param {
    /// `world.boxes.mass` (kg): Table 2.
    BoxMass,
    /// `world.boxes.size` (m): Table 3.
    BoxSize,
    /// `swarm.robots`: Table 4.
    Robots,
}

impl std::str::FromStr for Param {
    type Err = anyhow::Error;
    fn from_str(s: &str) -> anyhow::Result<Param> {
        match s {
            "box-mass" => Ok(Param::BoxMass),
            "box-size" => Ok(Param::BoxSize),
            "robots" => Ok(Param::Robots),
            o => bail!("--param {o}: expected box-mass, box-size or robots"),
        }
    }
}

impl Param {
    /// All three, in the paper's table order.
    pub const ALL: [Param; 3] = [Param::BoxMass, Param::BoxSize, Param::Robots];

    /// The setting it varies.
    pub fn setting(self) -> Setting {
        match self {
            Param::BoxMass => Setting::BoxMass,
            Param::BoxSize => Setting::BoxSize,
            Param::Robots => Setting::Robots,
        }
    }

    /// The command-line name (`box-mass`, `box-size`, `robots`), also the file stem.
    pub fn name(self) -> &'static str {
        self.setting().name()
    }

    /// The config field it sets.
    pub fn field(self) -> &'static str {
        self.setting().field()
    }

    /// Human description with our unit, for table headers and chart axes.
    pub fn title(self) -> &'static str {
        match self {
            Param::BoxMass => "box mass (kg)",
            Param::BoxSize => "box size (m)",
            Param::Robots => "robots",
        }
    }

    /// The paper's table number and caption.
    pub fn table(self) -> &'static str {
        match self {
            Param::BoxMass => "Table 2: box mass",
            Param::BoxSize => "Table 3: box size",
            Param::Robots => "Table 4: swarm size",
        }
    }

    /// The paper's published rows for this parameter.
    pub fn paper_rows(self) -> &'static [PaperRow] {
        match self {
            Param::BoxMass => &PAPER_TABLE2_BOX_MASS,
            Param::BoxSize => &PAPER_TABLE3_BOX_SIZE,
            Param::Robots => &PAPER_TABLE4_ROBOTS,
        }
    }

    /// The paper's values (our units).
    pub fn paper_values(self) -> Vec<f64> {
        self.paper_rows().iter().map(|r| r.value).collect()
    }

    /// The paper's row for `value`, if the paper has one.
    pub fn paper_row(self, value: f64) -> Option<PaperRow> {
        self.paper_rows()
            .iter()
            .copied()
            .find(|r| (r.value - value).abs() < 1e-9)
    }

    /// A short label for a value, e.g. "0.5 kg", "0.2 m", "3".
    pub fn label(self, value: f64) -> String {
        match self {
            Param::BoxMass => format!("{value} kg"),
            Param::BoxSize => format!("{value} m"),
            Param::Robots => format!("{value}"),
        }
    }

    /// `base` with the value applied, validated; errors name the option and the field.
    pub fn apply(self, base: &Config, value: f64) -> anyhow::Result<Config> {
        self.setting()
            .apply(base, value)
            .map_err(|e| anyhow::anyhow!("--param {e}"))
    }
}

/// Parse a comma-separated list of values ("0.5,1,1.5,2").
pub fn parse_values(list: &str) -> anyhow::Result<Vec<f64>> {
    let v: Vec<f64> = list
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .with_context(|| format!("--values: `{s}` is not a number"))
        })
        .collect::<anyhow::Result<_>>()?;
    if v.is_empty() {
        bail!("--values: empty list (expected e.g. 0.5,1,1.5,2)");
    }
    Ok(v)
}

/// The seeds of row `row` (0-based) of a sweep with run seed `seed`.
pub fn row_seeds(seed: u64, row: usize, episodes: usize) -> Vec<u64> {
    (0..episodes as u64)
        .map(|i| episode_seed(SeedDomain::Eval, seed, row as u64 + 1, i))
        .collect()
}

/// A learned policy or the scripted baseline, behind one type so sweeps can run either.
#[derive(Clone, Debug)]
pub enum AnyDriver {
    /// A trained MLP policy.
    Mlp(Box<MlpDriver>),
    /// The scripted baseline.
    Scripted(ScriptedDriver),
    /// The occlusion rule: the scripted baseline over `swarm.slots =
    /// "occlusion"` (each robot's own slot; the formation stays still).
    Occlusion(ScriptedDriver),
}

impl AnyDriver {
    /// Load a policy file.
    pub fn policy(path: &Path) -> anyhow::Result<AnyDriver> {
        Ok(AnyDriver::Mlp(Box::new(
            // The error names the file already.
            MlpDriver::load(path)?,
        )))
    }

    /// The scripted baseline.
    pub fn baseline() -> AnyDriver {
        AnyDriver::Scripted(ScriptedDriver::new())
    }

    /// The occlusion rule (see [`AnyDriver::Occlusion`]).
    pub fn occlusion() -> AnyDriver {
        AnyDriver::Occlusion(ScriptedDriver::new())
    }

    /// `cfg` as this driver runs it: an end-to-end policy over end-to-end
    /// robots, the occlusion rule over occlusion slots, others as given.
    pub fn layer_of(&self, cfg: &crate::config::Config) -> crate::config::Config {
        let mut cfg = cfg.clone();
        if self.is_end_to_end() {
            cfg.swarm.controller = crate::swarm::LowerLayer::EndToEnd;
        }
        if matches!(self, AnyDriver::Occlusion(_)) {
            cfg.swarm.slots = crate::swarm::SlotRule::Occlusion;
        }
        cfg
    }

    /// Whether this is an end-to-end policy (it drives the robots, not the U).
    pub fn is_end_to_end(&self) -> bool {
        matches!(self, AnyDriver::Mlp(d) if d.is_end_to_end())
    }

    /// Refuse a lower layer this driver cannot run over (an end-to-end policy
    /// needs the end-to-end layer and nothing else does; see
    /// [`MlpDriver::check_layer`]); `label` names the driver.
    pub fn check_layer(&self, cfg: &crate::config::Config, label: &str) -> anyhow::Result<()> {
        let layer = cfg.swarm.controller;
        match self {
            AnyDriver::Mlp(d) => d.check_config(cfg, label)?,
            AnyDriver::Scripted(_) | AnyDriver::Occlusion(_)
                if layer == crate::swarm::LowerLayer::EndToEnd =>
            {
                anyhow::bail!(
                    "{label}: the scripted baseline moves the formation; it cannot run end to end"
                )
            }
            AnyDriver::Scripted(_) | AnyDriver::Occlusion(_) => {}
        }
        Ok(())
    }
}

impl Driver for AnyDriver {
    fn attach(&self, env: &mut Foraging) {
        if let AnyDriver::Mlp(d) = self {
            Driver::<Foraging>::attach(d.as_ref(), env);
        }
    }
    fn reset(&mut self) {
        match self {
            AnyDriver::Mlp(d) => d.reset(),
            AnyDriver::Scripted(d) | AnyDriver::Occlusion(d) => d.reset(),
        }
    }
    fn act(&mut self, env: &Foraging, obs: &[f64], action: &mut [f64]) {
        match self {
            AnyDriver::Mlp(d) => d.act(env, obs, action),
            AnyDriver::Scripted(d) | AnyDriver::Occlusion(d) => d.act(env, obs, action),
        }
    }
}

/// One row of a sweep: our figures, the paper's (when it has the value) and the seeds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    /// The swept parameter.
    pub param: Param,
    /// Its value (kg, m or robots).
    pub value: f64,
    /// Our figures for this value (serialized inline: the same keys as [`Summary`]).
    #[serde(flatten)]
    pub summary: Summary,
    /// The paper's row for this value, if any.
    pub paper: Option<PaperRow>,
    /// Run seed of the sweep.
    pub seed: u64,
    /// Seed group of this row (row index + 1) in `episode_seed(Eval, seed, group, i)`.
    pub seed_group: u64,
    /// The episode seeds, in order.
    pub seeds: Vec<u64>,
}

/// Run a sweep: `episodes` episodes of `driver` for each value, on the current rayon
/// pool; `on_done(n)` is called after every `n` finished episodes (for a progress bar).
/// Every value is validated before any episode runs.
pub fn run_sweep<D>(
    base: &Config,
    param: Param,
    values: &[f64],
    driver: &D,
    episodes: usize,
    seed: u64,
    on_done: &(dyn Fn(u64) + Sync),
) -> anyhow::Result<Vec<SweepRow>>
where
    D: Driver + Clone + Send + Sync,
{
    if episodes == 0 {
        bail!("--episodes 0: need at least one episode per value");
    }
    let cfgs: Vec<Config> = values
        .iter()
        .map(|&v| param.apply(base, v))
        .collect::<anyhow::Result<_>>()?;
    let mut rows = Vec::with_capacity(values.len());
    // A few episodes per core per chunk keep the bar moving without changing results.
    let chunk = 4 * rayon::current_num_threads().max(1);
    for (row, (cfg, &value)) in cfgs.iter().zip(values).enumerate() {
        let env = Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?;
        let seeds = row_seeds(seed, row, episodes);
        let mut stats = Vec::with_capacity(episodes);
        for c in seeds.chunks(chunk) {
            stats.extend(run_many(&env, driver, c));
            on_done(c.len() as u64);
        }
        rows.push(SweepRow {
            param,
            value,
            summary: Summary::of(&stats),
            paper: param.paper_row(value),
            seed,
            seed_group: row as u64 + 1,
            seeds,
        });
    }
    Ok(rows)
}

fn opt(v: Option<f64>, digits: usize) -> String {
    v.map_or("—".into(), |x| format!("{x:.digits$}"))
}

/// The rows as a Markdown table, ours beside the paper's ("—" where the paper has no figure).
pub fn markdown_table(param: Param, rows: &[SweepRow]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| {} | episodes | success (ours, 95 % CI) | success (paper) | fail dist. mean cm (ours) | (paper) | fail dist. std cm (ours) | (paper) | CV (ours) | CV (paper) |",
        param.title()
    );
    let _ = writeln!(s, "|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
    for r in rows {
        let p = r.paper;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.value,
            r.summary.episodes,
            r.summary.success_with_ci(0),
            p.map_or("—".into(), |p| format!("{:.0} %", p.success_pct)),
            // A figure that does not exist (nothing or one failed) is "—".
            opt(r.summary.fail_mean_cm(), 2),
            opt(p.map(|p| p.fail_mean_cm), 2),
            opt(r.summary.fail_std_cm(), 2),
            opt(p.map(|p| p.fail_std_cm), 2),
            opt(r.summary.fail_cv(), 2),
            opt(p.and_then(|p| p.cv), 2),
        );
    }
    s
}

/// One line of a sweep's CSV.
#[derive(Serialize)]
struct CsvRow {
    param: &'static str,
    #[serde(serialize_with = "display")]
    value: f64,
    episodes: usize,
    successes: usize,
    #[serde(serialize_with = "display")]
    success_pct: f64,
    #[serde(serialize_with = "display_opt")]
    success_ci95_low_pct: Option<f64>,
    #[serde(serialize_with = "display_opt")]
    success_ci95_high_pct: Option<f64>,
    // Empty where the figure does not exist (nothing failed / nothing won).
    #[serde(serialize_with = "display_opt")]
    fail_distance_mean_cm: Option<f64>,
    #[serde(serialize_with = "display_opt")]
    fail_distance_std_cm: Option<f64>,
    #[serde(serialize_with = "display_opt")]
    cv: Option<f64>,
    #[serde(serialize_with = "display_opt")]
    mean_success_steps: Option<f64>,
    #[serde(serialize_with = "display")]
    mean_return: f64,
    #[serde(serialize_with = "display_opt")]
    paper_success_pct: Option<f64>,
    #[serde(serialize_with = "display_opt")]
    paper_fail_mean_cm: Option<f64>,
    #[serde(serialize_with = "display_opt")]
    paper_fail_std_cm: Option<f64>,
    #[serde(serialize_with = "display_opt")]
    paper_cv: Option<f64>,
    seed: u64,
    seed_group: u64,
    seeds: String,
}

/// The rows as CSV text (seeds space-separated in the last column; empty paper cells when absent).
pub fn csv_text(rows: &[SweepRow]) -> String {
    let rows: Vec<CsvRow> = rows
        .iter()
        .map(|r| {
            let seeds: Vec<String> = r.seeds.iter().map(u64::to_string).collect();
            CsvRow {
                param: r.param.name(),
                value: r.value,
                episodes: r.summary.episodes,
                successes: r.summary.successes,
                success_pct: 100.0 * r.summary.success_rate,
                success_ci95_low_pct: r.summary.success_ci95.map(|c| 100.0 * c[0]),
                success_ci95_high_pct: r.summary.success_ci95.map(|c| 100.0 * c[1]),
                fail_distance_mean_cm: r.summary.fail_mean_cm(),
                fail_distance_std_cm: r.summary.fail_std_cm(),
                cv: r.summary.fail_cv(),
                mean_success_steps: r.summary.success_steps(),
                mean_return: r.summary.mean_return,
                paper_success_pct: r.paper.map(|p| p.success_pct),
                paper_fail_mean_cm: r.paper.map(|p| p.fail_mean_cm),
                paper_fail_std_cm: r.paper.map(|p| p.fail_std_cm),
                paper_cv: r.paper.and_then(|p| p.cv),
                seed: r.seed,
                seed_group: r.seed_group,
                seeds: seeds.join(" "),
            }
        })
        .collect();
    to_csv(&rows)
}

/// Write the rows as CSV, atomically.
pub fn write_csv(path: &Path, rows: &[SweepRow]) -> anyhow::Result<()> {
    crate::files::write_atomic(path, csv_text(rows).as_bytes())
}

/// Draw success % per value, ours beside the paper's, as a grouped bar chart PNG.
pub fn save_chart(path: &Path, param: Param, rows: &[SweepRow], who: &str) -> anyhow::Result<()> {
    let chart = BarChart {
        title: format!("{} — success rate, {who} vs the paper", param.table()),
        subtitle: episodes_caption(rows),
        x_label: param.title().into(),
        y_label: "success (%)".into(),
        categories: rows.iter().map(|r| param.label(r.value)).collect(),
        groups: vec![
            BarGroup {
                name: format!("ours ({who})"),
                values: rows
                    .iter()
                    .map(|r| Some(100.0 * r.summary.success_rate))
                    .collect(),
                intervals: rows
                    .iter()
                    .map(|r| r.summary.success_ci95.map(|[a, b]| (100.0 * a, 100.0 * b)))
                    .collect(),
            },
            BarGroup {
                name: "paper".into(),
                values: rows
                    .iter()
                    .map(|r| r.paper.map(|p| p.success_pct))
                    .collect(),
                // The paper gives no interval.
                intervals: Vec::new(),
            },
        ],
        y_range: Some((0.0, 105.0)),
        ..BarChart::default()
    };
    grouped_bar_chart(path, &chart)
}

/// "N episodes a cell; whiskers: 95 % Wilson interval", or with the range
/// of N where the cells differ; empty without rows.
fn episodes_caption(rows: &[SweepRow]) -> String {
    let lo = rows.iter().map(|r| r.summary.episodes).min();
    let hi = rows.iter().map(|r| r.summary.episodes).max();
    match (lo, hi) {
        (Some(a), Some(b)) if a == b => {
            format!("{a} episodes a cell; whiskers: 95 % Wilson interval (the paper gives none)")
        }
        (Some(a), Some(b)) => format!(
            "{a}–{b} episodes a cell; whiskers: 95 % Wilson interval (the paper gives none)"
        ),
        _ => String::new(),
    }
}

/// Write `<param>.csv` and `<param>.png` into `dir`; returns their paths.
pub fn save_sweep(
    dir: &Path,
    param: Param,
    rows: &[SweepRow],
    who: &str,
) -> anyhow::Result<(std::path::PathBuf, std::path::PathBuf)> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let csv = dir.join(format!("{}.csv", param.name()));
    let png = dir.join(format!("{}.png", param.name()));
    write_csv(&csv, rows)?;
    save_chart(&png, param, rows, who)?;
    Ok((csv, png))
}
