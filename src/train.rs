//! `forage train` with CMA-ES: the run folder, the iteration loop, checkpoints
//! and resume.
//!
//! Every candidate of an iteration is scored on the same episodes (common random
//! numbers): seeds come from (run seed, iteration, episode index) only, so the
//! result does not depend on the number of threads, and a resumed run continues
//! exactly where the killed one stopped.
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{bail, Context};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::driver::MlpDriver;
use crate::episode::{episode_seed, run_episode, SeedDomain};
use crate::learn::cmaes::{CmaEs, CmaMode, CmaOptions};
use crate::policy::{write_atomic, Mlp, PolicyFile};
use crate::render::charts::{training_curve, Marker};
use crate::task::foraging::{Foraging, ACT_DIM, OBS_DIM};
use crate::task::EpisodeStats;

/// The paper's network: 6 → 64 tanh → 64 tanh → 3 linear.
pub const PAPER_SIZES: [usize; 4] = [OBS_DIM, 64, 64, ACT_DIM];

/// CMA-ES generations per session by default (the paper gives no number; a
/// seed-1 run continued to 1,200 found no better policy, docs/RESULTS.md).
pub const DEFAULT_ITERATIONS: usize = 600;

/// Training options (stored in the run folder as `train.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainOptions {
    /// Iterations (CMA-ES generations) to run in total.
    pub iterations: usize,
    /// Run seed: network initialisation, CMA-ES sampling, episode seeds.
    pub seed: u64,
    /// `full` (the paper's full covariance) or `sep` (diagonal).
    pub cma: String,
    /// Population size λ (the paper: 8).
    pub popsize: usize,
    /// Initial step size σ₀ (the paper: 0.1).
    pub sigma0: f64,
    /// Episodes per candidate (the paper: 3).
    pub episodes: usize,
    /// Hidden layer widths (the paper: 64, 64).
    pub hidden: Vec<usize>,
    /// Every this many iterations, the distribution mean and the iteration's best
    /// candidate are scored on `validate_episodes` held-out episodes, and
    /// `best.json` is the best validated policy (0 = never; then `best.json` is
    /// the best 3-episode candidate, which selection on noise flatters).
    pub validate_every: usize,
    /// Episodes of each validation (seeds of their own domain, never used for
    /// training updates or for `forage eval`).
    pub validate_episodes: usize,
    /// The best this many validated policies are kept as finalists; at the end
    /// they are re-scored on `final_episodes` fresh validation episodes and the
    /// winner becomes `best.json` (0 = keep the best single validation). Picking
    /// the best of ~100 noisy 24-episode validations flatters the winner.
    #[serde(default = "default_finalists")]
    pub finalists: usize,
    /// Episodes of the finalists' re-validation.
    #[serde(default = "default_final_episodes")]
    pub final_episodes: usize,
    /// Train over a distribution of settings instead of the config's one
    /// (each episode draws its own from its seed); `None` = the paper's fixed setting.
    #[serde(default)]
    pub randomize: Option<Randomize>,
    /// Start the search from this policy file's weights instead of a fresh
    /// initialisation (fine-tuning, e.g. a robust policy from the paper's).
    #[serde(default)]
    pub init: Option<String>,
}

fn default_finalists() -> usize {
    5
}

fn default_final_episodes() -> usize {
    100
}

/// Ranges the setting is drawn from, uniformly and per episode
/// (`robots=2..10,box-size=0.1..0.4,box-mass=0.5..2`; bounds inclusive).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Randomize {
    /// Number of robots.
    pub robots: Option<(usize, usize)>,
    /// Box side (m).
    pub box_size: Option<(f64, f64)>,
    /// Box mass (kg).
    pub box_mass: Option<(f64, f64)>,
}

impl std::str::FromStr for Randomize {
    type Err = anyhow::Error;

    fn from_str(text: &str) -> anyhow::Result<Randomize> {
        let mut r = Randomize::default();
        for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (key, range) = part
                .split_once('=')
                .ok_or_else(|| anyhow::anyhow!("--randomize `{part}`: expected KEY=LOW..HIGH"))?;
            let (lo, hi) = range.split_once("..").ok_or_else(|| {
                anyhow::anyhow!("--randomize `{part}`: expected a range LOW..HIGH")
            })?;
            let num = |v: &str| -> anyhow::Result<f64> {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| anyhow::anyhow!("--randomize `{part}`: `{v}` is not a number"))
            };
            let (a, b) = (num(lo)?, num(hi)?);
            if a > b || a <= 0.0 {
                bail!("--randomize `{part}`: expected 0 < LOW ≤ HIGH");
            }
            match key.trim() {
                "robots" => {
                    if a.fract() != 0.0 || b.fract() != 0.0 {
                        bail!("--randomize `{part}`: robot counts are whole numbers");
                    }
                    r.robots = Some((a as usize, b as usize));
                }
                "box-size" => r.box_size = Some((a, b)),
                "box-mass" => r.box_mass = Some((a, b)),
                k => bail!("--randomize: unknown key `{k}` (expected robots, box-size, box-mass)"),
            }
        }
        Ok(r)
    }
}

impl Randomize {
    /// The setting of the episode with this seed (a stream of its own, so the
    /// episode's placement and noise are unaffected).
    pub fn sample(&self, base: &Config, seed: u64) -> Config {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_0F5E_7714_6500);
        let mut c = base.clone();
        if let Some((a, b)) = self.robots {
            c.swarm.robots = rng.random_range(a..=b);
        }
        if let Some((a, b)) = self.box_size {
            c.world.boxes.size = rng.random_range(a..=b);
        }
        if let Some((a, b)) = self.box_mass {
            c.world.boxes.mass = rng.random_range(a..=b);
        }
        c
    }

    /// Check every setting at the range's corners is a valid config.
    pub fn validate(&self, base: &Config) -> anyhow::Result<()> {
        for pick in 0..8u32 {
            let mut c = base.clone();
            let corner = |(a, b): (f64, f64), bit: u32| if pick >> bit & 1 == 1 { b } else { a };
            if let Some((a, b)) = self.robots {
                c.swarm.robots = corner((a as f64, b as f64), 0) as usize;
            }
            if let Some(r) = self.box_size {
                c.world.boxes.size = corner(r, 1);
            }
            if let Some(r) = self.box_mass {
                c.world.boxes.mass = corner(r, 2);
            }
            c.validate()
                .map_err(|e| anyhow::anyhow!("--randomize leads to an invalid setting: {e}"))?;
        }
        Ok(())
    }
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            iterations: DEFAULT_ITERATIONS,
            seed: 1,
            cma: "full".into(),
            popsize: 8,
            sigma0: 0.1,
            episodes: 3,
            hidden: vec![64, 64],
            validate_every: 10,
            validate_episodes: 24,
            finalists: default_finalists(),
            final_episodes: default_final_episodes(),
            randomize: None,
            init: None,
        }
    }
}

impl TrainOptions {
    fn mode(&self) -> anyhow::Result<CmaMode> {
        match self.cma.as_str() {
            "full" => Ok(CmaMode::Full),
            "sep" => Ok(CmaMode::Sep),
            o => bail!("--cma {o}: expected `full` or `sep`"),
        }
    }

    /// Layer sizes of the network.
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![OBS_DIM];
        s.extend(&self.hidden);
        s.push(ACT_DIM);
        s
    }
}

/// One row of `log.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LogRow {
    /// Iteration (1-based).
    pub iteration: usize,
    /// Mean over candidates of their mean episode return.
    pub mean_reward: f64,
    /// Best candidate's mean episode return.
    pub max_reward: f64,
    /// Fraction of this iteration's episodes that delivered the box.
    pub success_rate: f64,
    /// Macro steps simulated in this iteration.
    pub sim_steps: u64,
    /// Wall seconds this iteration took.
    pub wall_seconds: f64,
    /// Validation success rate of the policy kept as best after this iteration
    /// (NaN when no validation ran this iteration).
    #[serde(deserialize_with = "null_as_nan")]
    pub val_success: f64,
    /// Its validation mean return (NaN when no validation ran).
    #[serde(deserialize_with = "null_as_nan")]
    pub val_return: f64,
}

const LOG_HEADER: &str =
    "iteration,mean_reward,max_reward,success_rate,sim_steps,wall_seconds,val_success,val_return";

impl LogRow {
    fn csv(&self) -> String {
        format!(
            "{},{},{},{},{},{:.3},{},{}",
            self.iteration,
            self.mean_reward,
            self.max_reward,
            self.success_rate,
            self.sim_steps,
            self.wall_seconds,
            self.val_success,
            self.val_return
        )
    }
}

/// Refuse to resume a run folder whose stored options (`same` = they match the
/// requested ones, ignoring the run length) or `config.toml` differ.
pub fn check_resumable(
    out: &Path,
    same: bool,
    stored: &impl std::fmt::Debug,
    cfg: &Config,
) -> anyhow::Result<()> {
    if !same {
        bail!(
            "{}: cannot resume: the run was started with different options ({:?})",
            out.display(),
            stored
        );
    }
    if Config::load(&out.join("config.toml"))? != *cfg {
        bail!(
            "{}: cannot resume: config differs from the run's config.toml",
            out.display()
        );
    }
    Ok(())
}

/// JSON has no NaN or infinities (serde_json writes them as `null`); read a
/// `null` back as NaN ("no value").
pub fn null_as_nan<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Read a `null` back as −∞ (a best score before any score).
fn null_as_neg_inf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
}

/// What the checkpoint holds besides the optimiser state.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Progress {
    iterations_done: usize,
    /// The optimiser state file (in the run folder) matching `iterations_done`.
    cma_file: String,
    #[serde(deserialize_with = "null_as_neg_inf")]
    best_fitness: f64,
    best_params: Vec<f64>,
    best_iteration: usize,
    /// (success rate, mean return) of `best_params` on the validation episodes.
    best_validation: Option<(f64, f64)>,
    /// The best validated policies so far, best first (see `TrainOptions::finalists`).
    #[serde(default)]
    finalists: Vec<Finalist>,
    /// The finalist that won the re-validation, once the run has finished.
    #[serde(default)]
    final_pick: Option<FinalScore>,
    log: Vec<LogRow>,
}

/// A validated policy kept for the final re-validation.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Finalist {
    iteration: usize,
    params: Vec<f64>,
    /// (success rate, mean return) on the regular validation episodes.
    validation: (f64, f64),
}

/// One finalist's re-validation result.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FinalScore {
    /// Iteration the finalist was validated at.
    pub iteration: usize,
    /// Its success rate on the regular validation episodes.
    pub validation_success: f64,
    /// Its success rate on the re-validation episodes.
    pub success: f64,
    /// Its mean return on the re-validation episodes.
    pub mean_return: f64,
}

/// (success, return) ordering of validation results: higher success wins, then
/// higher return.
pub(crate) fn better_validation(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 > b.0 || (a.0 == b.0 && a.1 > b.1)
}

impl Progress {
    /// Where `best.json` comes from, for the curve: (iteration, label).
    fn best_marker(&self) -> Option<(usize, String)> {
        match &self.final_pick {
            Some(f) => Some((
                f.iteration,
                format!("best.json (re-validated {:.0} %)", 100.0 * f.success),
            )),
            None => self.best_validation.map(|(s, _)| {
                (
                    self.best_iteration,
                    format!("best.json (validation {:.0} %)", 100.0 * s),
                )
            }),
        }
    }

    /// Offer a validated policy to the finalists (kept sorted, at most `k`).
    fn offer_finalist(&mut self, k: usize, iteration: usize, params: &[f64], v: (f64, f64)) {
        if k == 0 {
            return;
        }
        let pos = self
            .finalists
            .iter()
            .position(|f| better_validation(v, f.validation))
            .unwrap_or(self.finalists.len());
        if pos < k {
            self.finalists.insert(
                pos,
                Finalist {
                    iteration,
                    params: params.to_vec(),
                    validation: v,
                },
            );
            self.finalists.truncate(k);
        }
    }
}

/// The files of a run folder.
pub struct RunDir {
    /// The folder.
    pub dir: PathBuf,
}

impl RunDir {
    fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }
}

/// Where an episode's environment comes from.
pub enum EnvSource {
    /// One setting: a prepared environment, cloned per episode.
    Fixed(Box<Foraging>),
    /// A setting drawn per episode from its seed.
    Randomized(Box<Config>, Randomize),
}

impl EnvSource {
    /// The environments of `cfg`, or of a distribution around it.
    pub fn new(cfg: &Config, randomize: Option<&Randomize>) -> anyhow::Result<EnvSource> {
        Ok(match randomize {
            None => EnvSource::Fixed(Box::new(Foraging::new(&cfg.world, &cfg.swarm, &cfg.task)?)),
            Some(r) => {
                r.validate(cfg)?;
                EnvSource::Randomized(Box::new(cfg.clone()), r.clone())
            }
        })
    }

    /// The environment for the episode with this seed.
    pub fn env(&self, seed: u64) -> Foraging {
        match self {
            EnvSource::Fixed(t) => (**t).clone(),
            EnvSource::Randomized(base, r) => {
                let c = r.sample(base, seed);
                Foraging::new(&c.world, &c.swarm, &c.task)
                    .expect("the base config's rule base loaded when the run started")
            }
        }
    }
}

/// Score candidates: every candidate on the same `seeds`, in parallel over
/// (candidate, episode) pairs, results in index order.
pub fn score(
    envs: &EnvSource,
    sizes: &[usize],
    candidates: &[Vec<f64>],
    seeds: &[u64],
) -> Vec<Vec<EpisodeStats>> {
    let jobs: Vec<(usize, usize)> = (0..candidates.len())
        .flat_map(|c| (0..seeds.len()).map(move |e| (c, e)))
        .collect();
    let results: Vec<EpisodeStats> = jobs
        .par_iter()
        .map(|&(c, e)| {
            let mut mlp = Mlp::new(sizes);
            mlp.set_flat(&candidates[c]);
            let mut driver = MlpDriver::new(mlp, None).expect("sizes match the task");
            let mut env = envs.env(seeds[e]);
            run_episode(&mut env, &mut driver, seeds[e], None)
        })
        .collect();
    results.chunks(seeds.len()).map(|c| c.to_vec()).collect()
}

/// (success rate, mean return) of some episodes: what a validation scores.
pub fn success_and_return(st: &[EpisodeStats]) -> (f64, f64) {
    let s = crate::episode::Summary::of(st);
    (s.success_rate, s.mean_return)
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

/// Write a policy file for `params` with the run's metadata.
pub fn policy_file(
    sizes: &[usize],
    params: &[f64],
    cfg: &Config,
    opts: &TrainOptions,
    iteration: usize,
    fitness: f64,
) -> PolicyFile {
    let mut mlp = Mlp::new(sizes);
    mlp.set_flat(params);
    let meta = serde_json::json!({
        "algorithm": "cma-es",
        "cma": opts.cma,
        "seed": opts.seed,
        "iteration": iteration,
        "fitness_mean_return": fitness,
        "git_commit": git_commit(),
        "train_options": opts,
        "config": cfg,
    });
    PolicyFile::new(&mlp, None, meta)
}

/// The current git commit, if the binary runs inside a checkout.
pub fn git_commit() -> String {
    std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_else(|| "unknown".into())
}

/// Called after every iteration with the new log row (for progress output).
pub type OnIteration<'a> = &'a mut dyn FnMut(&LogRow, usize);

/// Train (or resume) into `out`; returns the log.
pub fn train(
    cfg: &Config,
    opts: &TrainOptions,
    out: &Path,
    resume: bool,
    on_iter: OnIteration,
) -> anyhow::Result<Vec<LogRow>> {
    let run = RunDir {
        dir: out.to_path_buf(),
    };
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let mode = opts.mode()?;
    let sizes = opts.sizes();
    let prog_path = run.path("checkpoint.json");
    let (mut es, mut prog) = if resume && prog_path.exists() {
        let stored: TrainOptions = serde_json::from_str(
            &std::fs::read_to_string(run.path("train.json"))
                .with_context(|| format!("{}: cannot read train.json to resume", out.display()))?,
        )
        .with_context(|| format!("{}/train.json", out.display()))?;
        let same = TrainOptions {
            iterations: opts.iterations,
            ..stored.clone()
        } == *opts;
        check_resumable(out, same, &stored, cfg)?;
        let prog: Progress = serde_json::from_str(&std::fs::read_to_string(&prog_path)?)
            .with_context(|| format!("{}: corrupt checkpoint", prog_path.display()))?;
        let ckpt = run.path(&prog.cma_file);
        let es = CmaEs::load(&ckpt).with_context(|| format!("{}", ckpt.display()))?;
        (es, prog)
    } else {
        if resume {
            eprintln!(
                "note: no checkpoint in {}, starting a new run",
                out.display()
            );
        }
        write_atomic(&run.path("config.toml"), cfg.to_toml().as_bytes())?;
        write_atomic(
            &run.path("train.json"),
            serde_json::to_string_pretty(opts)?.as_bytes(),
        )?;
        let mut mlp = Mlp::new(&sizes);
        mlp.init(opts.seed);
        if let Some(path) = &opts.init {
            let start = PolicyFile::load(path)?.mlp()?;
            if start.sizes() != sizes.as_slice() {
                bail!(
                    "--init {path}: network {:?} does not match this run's {:?}",
                    start.sizes(),
                    sizes
                );
            }
            mlp.set_flat(start.flat());
        }
        let es = CmaEs::new(
            mlp.flat().to_vec(),
            opts.sigma0,
            CmaOptions {
                popsize: Some(opts.popsize),
                mode,
                seed: opts.seed,
            },
        )?;
        let prog = Progress {
            iterations_done: 0,
            cma_file: String::new(),
            best_fitness: f64::NEG_INFINITY,
            best_params: mlp.flat().to_vec(),
            best_iteration: 0,
            best_validation: None,
            finalists: Vec::new(),
            final_pick: None,
            log: Vec::new(),
        };
        (es, prog)
    };
    let envs = EnvSource::new(cfg, opts.randomize.as_ref())?;
    write_log(&run, &prog.log)?;
    while prog.iterations_done < opts.iterations {
        let t0 = Instant::now();
        let it = prog.iterations_done + 1;
        let seeds: Vec<u64> = (0..opts.episodes as u64)
            .map(|e| episode_seed(SeedDomain::Train, opts.seed, it as u64, e))
            .collect();
        let cands = es.ask();
        let stats = score(&envs, &sizes, &cands, &seeds);
        let returns: Vec<f64> = stats
            .iter()
            .map(|eps| mean(eps.iter().map(|s| s.ret)))
            .collect();
        let fitness: Vec<f64> = returns.iter().map(|r| -r).collect();
        es.tell(&fitness)?;
        let (bi, &br) = returns
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            .expect("population is not empty");
        if opts.validate_every == 0 && br > prog.best_fitness {
            prog.best_fitness = br;
            prog.best_params = cands[bi].clone();
            prog.best_iteration = it;
            policy_file(&sizes, &cands[bi], cfg, opts, it, br).save(run.path("best.json"))?;
        }
        let (mut val_success, mut val_return) = (f64::NAN, f64::NAN);
        if opts.validate_every > 0 && it % opts.validate_every == 0 {
            let vseeds: Vec<u64> = (0..opts.validate_episodes as u64)
                .map(|e| episode_seed(SeedDomain::Validation, opts.seed, 0, e))
                .collect();
            let pair = [es.mean().to_vec(), cands[bi].clone()];
            let vstats = score(&envs, &sizes, &pair, &vseeds);
            for (params, st) in pair.iter().zip(&vstats) {
                let v = success_and_return(st);
                prog.offer_finalist(opts.finalists, it, params, v);
                let better = match prog.best_validation {
                    None => true,
                    Some(b) => better_validation(v, b),
                };
                if better {
                    prog.best_validation = Some(v);
                    prog.best_fitness = v.1;
                    prog.best_params = params.clone();
                    prog.best_iteration = it;
                    policy_file(&sizes, params, cfg, opts, it, v.1).save(run.path("best.json"))?;
                }
            }
            if let Some(b) = prog.best_validation {
                (val_success, val_return) = b;
            }
        }
        let all: Vec<&EpisodeStats> = stats.iter().flatten().collect();
        let row = LogRow {
            iteration: it,
            mean_reward: mean(returns.iter().copied()),
            max_reward: br,
            success_rate: mean(all.iter().map(|s| s.success as u8 as f64)),
            sim_steps: all.iter().map(|s| s.steps as u64).sum(),
            wall_seconds: t0.elapsed().as_secs_f64(),
            val_success,
            val_return,
        };
        prog.log.push(row.clone());
        prog.iterations_done = it;
        prog.final_pick = None;
        // Optimiser state under a new name first, then the progress that names
        // it, then drop the old state: a kill at any point leaves a consistent pair.
        // The eigenbasis has a file of its own, rewritten only when it changes
        // (every 121 generations at n = 4,803): 92 MB a generation, not 369.
        let old = std::mem::replace(&mut prog.cma_file, format!("checkpoint-{it:05}.cma"));
        let basis = format!("eigenbasis-{:05}.cma", es.eigen_count());
        es.save_with_basis(run.path(&prog.cma_file), Some(run.path(&basis)))?;
        write_atomic(&prog_path, serde_json::to_string(&prog)?.as_bytes())?;
        if !old.is_empty() {
            let _ = std::fs::remove_file(run.path(&old));
        }
        remove_stale_bases(&run.dir, &basis);
        policy_file(&sizes, es.mean(), cfg, opts, it, f64::NAN).save(run.path("mean.json"))?;
        write_log(&run, &prog.log)?;
        if it % 10 == 0 {
            draw_curve(&run, &prog.log, prog.best_marker())?;
        }
        on_iter(&row, it);
    }
    if prog.final_pick.is_none() && opts.final_episodes > 0 && !prog.finalists.is_empty() {
        revalidate_finalists(&run, &envs, &sizes, cfg, opts, &mut prog)?;
        write_atomic(&prog_path, serde_json::to_string(&prog)?.as_bytes())?;
    }
    draw_curve(&run, &prog.log, prog.best_marker())?;
    Ok(prog.log)
}

/// Delete the eigenbasis files of a run folder other than `keep` (once the
/// checkpoint naming `keep` is in place, nothing names the others).
fn remove_stale_bases(dir: &Path, keep: &str) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.starts_with("eigenbasis-") && name.ends_with(".cma") && name != keep {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// The finalist re-validation result of a finished run folder, if it has one.
pub fn final_pick(out: &Path) -> anyhow::Result<Option<FinalScore>> {
    let path = out.join("checkpoint.json");
    let prog: Progress = serde_json::from_str(
        &std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?,
    )
    .with_context(|| format!("{}: corrupt checkpoint", path.display()))?;
    Ok(prog.final_pick)
}

/// Re-score the finalists on `final_episodes` validation episodes they were
/// never selected on, write the winner to `best.json` and every score to
/// `finalists.csv`.
fn revalidate_finalists(
    run: &RunDir,
    envs: &EnvSource,
    sizes: &[usize],
    cfg: &Config,
    opts: &TrainOptions,
    prog: &mut Progress,
) -> anyhow::Result<()> {
    // Index 1 of the validation domain: disjoint from the regular validation
    // episodes (index 0), from training and from `forage eval`.
    let seeds: Vec<u64> = (0..opts.final_episodes as u64)
        .map(|e| episode_seed(SeedDomain::Validation, opts.seed, 1, e))
        .collect();
    let params: Vec<Vec<f64>> = prog.finalists.iter().map(|f| f.params.clone()).collect();
    let stats = score(envs, sizes, &params, &seeds);
    let scores: Vec<FinalScore> = prog
        .finalists
        .iter()
        .zip(&stats)
        .map(|(f, st)| {
            let (success, mean_return) = success_and_return(st);
            FinalScore {
                iteration: f.iteration,
                validation_success: f.validation.0,
                success,
                mean_return,
            }
        })
        .collect();
    let mut win = 0;
    for (i, s) in scores.iter().enumerate() {
        let w = &scores[win];
        if better_validation((s.success, s.mean_return), (w.success, w.mean_return)) {
            win = i;
        }
    }
    let mut csv = Vec::new();
    writeln!(
        csv,
        "rank,iteration,validation_success,final_success,final_mean_return,chosen"
    )?;
    for (i, s) in scores.iter().enumerate() {
        writeln!(
            csv,
            "{},{},{},{},{},{}",
            i + 1,
            s.iteration,
            s.validation_success,
            s.success,
            s.mean_return,
            i == win
        )?;
    }
    write_atomic(&run.path("finalists.csv"), &csv)?;
    let w = scores[win].clone();
    let mut file = policy_file(
        sizes,
        &prog.finalists[win].params,
        cfg,
        opts,
        w.iteration,
        w.mean_return,
    );
    file.metadata["revalidation"] = serde_json::json!({
        "episodes": opts.final_episodes,
        "success_rate": w.success,
        "mean_return": w.mean_return,
        "finalists": scores.len(),
    });
    file.save(run.path("best.json"))?;
    prog.best_params = prog.finalists[win].params.clone();
    prog.best_iteration = w.iteration;
    prog.best_fitness = w.mean_return;
    prog.final_pick = Some(w);
    Ok(())
}

fn write_log(run: &RunDir, log: &[LogRow]) -> anyhow::Result<()> {
    let mut s = Vec::new();
    writeln!(s, "{LOG_HEADER}")?;
    for r in log {
        writeln!(s, "{}", r.csv())?;
    }
    write_atomic(&run.path("log.csv"), &s)?;
    Ok(())
}

/// `curve.png` (the paper's Figure 6): mean and max reward per iteration, with
/// the iteration `best.json` comes from marked.
fn draw_curve(run: &RunDir, log: &[LogRow], best: Option<(usize, String)>) -> anyhow::Result<()> {
    if log.is_empty() {
        return Ok(());
    }
    let rows: Vec<(f64, f64, f64)> = log
        .iter()
        .map(|r| (r.iteration as f64, r.mean_reward, r.max_reward))
        .collect();
    let marker = best.map(|(it, label)| Marker {
        x: it as f64,
        label,
    });
    training_curve(
        &run.path("curve.png"),
        &rows,
        marker,
        "CMA-ES: reward per iteration",
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn empty() -> Progress {
        Progress {
            iterations_done: 0,
            cma_file: String::new(),
            best_fitness: f64::NEG_INFINITY,
            best_params: Vec::new(),
            best_iteration: 0,
            best_validation: None,
            finalists: Vec::new(),
            final_pick: None,
            log: Vec::new(),
        }
    }

    #[test]
    fn finalists_keep_the_best_k_validations_in_order() {
        let mut p = empty();
        for (it, v) in [
            (1, (0.2, -500.0)),
            (2, (0.5, -300.0)),
            (3, (0.2, -400.0)),
            (4, (0.1, 0.0)),
            (5, (0.5, -350.0)),
        ] {
            p.offer_finalist(3, it, &[it as f64], v);
        }
        let its: Vec<usize> = p.finalists.iter().map(|f| f.iteration).collect();
        // Success first, return breaks ties; iteration 1 and 4 fall out.
        assert_eq!(its, vec![2, 5, 3]);
        assert_eq!(p.finalists[1].params, vec![5.0]);
        p.offer_finalist(0, 6, &[6.0], (1.0, 0.0));
        assert_eq!(p.finalists.len(), 3, "k = 0 keeps nothing new");
    }
}
