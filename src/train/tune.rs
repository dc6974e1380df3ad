//! `forage fuzzy tune` (issue #36): the paper's future work — keep a learned
//! macro policy, change only the fuzzy rules. The default evolution strategy
//! (sep-CMA-ES) moves a rule base's [`Knobs`] (its vertices and consequents,
//! every order relation among them kept, so the rules say what they said)
//! while the frozen formation policy drives the U; the fitness is the mean
//! return of equation (7), every candidate on the same episodes.
//!
//! The run folder is `forage train`'s: `config.toml`, `tune.json` (these
//! options), `start.fll` (the rule base it started from), `log.csv` (the
//! common [`LogRow`] columns), `checkpoint.json` with the strategy's state
//! file, `best.fll` (the mean with the best validation: success, then return)
//! and `mean.fll`. Seeds come from (run seed, iteration, episode) only and
//! every result is gathered in order, so a run does not depend on the thread
//! count and a killed run resumes to the same bytes.
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::run::{check_resumable, mean_or, wall_seconds, write_atomic, write_log, LogRow, RunDir};
use crate::config::Config;
use crate::driver::{Driver, MlpDriver};
use crate::episode::{episode_seed, run_episode, SeedDomain};
use crate::learn::registry::{self, Runs, Spec};
use crate::swarm::{Controller, LowerLayer};
use crate::task::{EpisodeStats, Foraging};
use forage_fuzzy::{Engine, Knobs};

/// The strategy that tunes: the default evolution strategy's.
const ALGO: &str = "sepcma";

/// What a tuning run is told (stored as `tune.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuneOptions {
    /// The frozen formation policy (a `forage train` policy file).
    pub policy: String,
    /// Seed of the strategy and of the episodes.
    pub seed: u64,
    /// Candidates a generation.
    pub popsize: usize,
    /// Initial step size, in units of each variable's range.
    pub sigma0: f64,
    /// Episodes each candidate is scored on (the same for all of a generation).
    pub episodes: usize,
    /// Generations at most.
    pub iterations: usize,
    /// Also stop once this many macro steps are simulated (0: no budget).
    pub max_sim_steps: u64,
    /// Validate the mean every this many generations (and at the last).
    pub validate_every: usize,
    /// Episodes of a validation.
    pub validate_episodes: usize,
    /// Return points a second of contact costs (robot–robot pair-s plus
    /// robot–wall robot-s), in the fitness and the validation's return. Left
    /// out of `tune.json` at 0, so runs without it keep their bytes.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub contact_cost: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

/// An episode's return less the price of its contacts (`cost` a second).
fn priced(e: &EpisodeStats, cost: f64) -> f64 {
    e.ret - cost * (e.safety.robot_contact_s + e.safety.wall_contact_s)
}

impl TuneOptions {
    fn check(&self) -> anyhow::Result<()> {
        if self.popsize < 2 || self.episodes == 0 || self.iterations == 0 {
            bail!("--popsize must be at least 2, --episodes and --iterations at least 1");
        }
        if !(self.sigma0 > 0.0 && self.sigma0 <= 1.0) {
            bail!(
                "--sigma0 {}: expected a step in (0, 1] of each variable's range",
                self.sigma0
            );
        }
        if !(self.contact_cost.is_finite() && self.contact_cost >= 0.0) {
            bail!(
                "--contact-cost {}: expected return points a second of contact, >= 0",
                self.contact_cost
            );
        }
        if self.validate_every == 0 || self.validate_episodes == 0 {
            bail!("--validate-every and --validate-episodes must be at least 1: best.fll is the best validated rule base");
        }
        Ok(())
    }
}

/// The progress record (`checkpoint.json`), written atomically every generation.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Progress {
    iterations_done: usize,
    /// The strategy's state file in the run folder.
    search_file: String,
    /// (success rate, mean return) of `best.fll` on the validation episodes.
    best_validation: Option<(f64, f64)>,
    best_iteration: usize,
    log: Vec<LogRow>,
}

/// What every candidate is scored with.
struct Bench<'a> {
    cfg: &'a Config,
    start: &'a Engine,
    knobs: &'a Knobs,
    driver: &'a MlpDriver,
}

impl Bench<'_> {
    /// The scenario with the rule base of knobs `x`.
    fn scenario(&self, x: &[f64]) -> anyhow::Result<Foraging> {
        let c = &self.cfg;
        let controller = Controller::new(self.knobs.apply(self.start, x))?;
        Ok(Foraging::with_controller(
            &c.world, &c.swarm, &c.task, controller,
        ))
    }

    /// Every candidate on `seeds`, in parallel over (candidate, episode), in order.
    fn score(&self, cands: &[Vec<f64>], seeds: &[u64]) -> anyhow::Result<Vec<Vec<EpisodeStats>>> {
        let envs = cands
            .iter()
            .map(|x| self.scenario(x))
            .collect::<anyhow::Result<Vec<_>>>()?;
        let n = seeds.len();
        let flat: Vec<EpisodeStats> = (0..cands.len() * n)
            .into_par_iter()
            .map(|j| {
                let mut env = envs[j / n].clone();
                let mut d = self.driver.clone();
                run_episode(
                    &mut env,
                    &mut d as &mut dyn Driver<Foraging>,
                    seeds[j % n],
                    None,
                )
            })
            .collect();
        Ok(flat.chunks(n).map(<[_]>::to_vec).collect())
    }
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    mean_or(v, f64::NAN)
}

/// `rules` as FLL text with a header naming how it was made.
fn fll_file(e: &Engine, what: &str) -> String {
    format!("# {what}\n{}", e.to_fll())
}

/// Tune (or resume) into `out`; returns the log. `progress` gets every
/// generation's log row.
pub fn tune(
    cfg: &Config,
    opts: &TuneOptions,
    out: &Path,
    resume: bool,
    progress: &mut dyn FnMut(&LogRow),
) -> anyhow::Result<Vec<LogRow>> {
    opts.check()?;
    if cfg.swarm.controller != LowerLayer::Fuzzy {
        bail!(
            "--controller {}: tuning changes the fuzzy rules, which only the fuzzy layer runs",
            cfg.swarm.controller.name()
        );
    }
    let driver = MlpDriver::load(Path::new(&opts.policy))?;
    driver.check_config(cfg, &opts.policy)?;
    let run = RunDir {
        dir: out.to_path_buf(),
    };
    std::fs::create_dir_all(out).with_context(|| format!("cannot create `{}`", out.display()))?;
    let Some(alg) = registry::find(ALGO) else {
        bail!("the registry has no {ALGO}");
    };
    let Runs::AskTell { new, load, .. } = alg.runs else {
        bail!("{ALGO} is not an evolution strategy");
    };
    let prog_path = run.path("checkpoint.json");
    let start_path = run.path("start.fll");
    let resuming = resume && prog_path.exists();
    if resuming {
        let stored: TuneOptions = serde_json::from_str(
            &std::fs::read_to_string(run.path("tune.json"))
                .with_context(|| format!("{}: cannot read tune.json to resume", out.display()))?,
        )
        .with_context(|| format!("{}/tune.json", out.display()))?;
        let same = TuneOptions {
            iterations: opts.iterations,
            max_sim_steps: opts.max_sim_steps,
            ..stored.clone()
        } == *opts;
        check_resumable(out, same, &stored, cfg)?;
    } else if resume {
        tracing::warn!(
            "note: no checkpoint in {}, starting a new run",
            out.display()
        );
    }
    // A resumed run starts from the rule base its folder records.
    let start = if resuming {
        forage_fuzzy::load_ready_engine(&start_path)?
    } else {
        cfg.swarm.controller()?.engine().clone()
    };
    let knobs = Knobs::of(&start);
    if knobs.is_empty() {
        bail!("the rule base has no vertices or consequents to tune");
    }
    let (mut es, mut prog) = if resuming {
        let text = std::fs::read_to_string(&prog_path)
            .with_context(|| format!("cannot read {}", prog_path.display()))?;
        let prog: Progress = serde_json::from_str(&text)
            .with_context(|| format!("{}: corrupt tuning checkpoint", prog_path.display()))?;
        let es = load(&run.path(&prog.search_file))
            .map_err(|e| anyhow::anyhow!("{}: {e}", prog.search_file))?;
        (es, prog)
    } else {
        write_atomic(
            &start_path,
            fll_file(&start, "the rule base this run started from").as_bytes(),
        )?;
        write_atomic(&run.path("config.toml"), cfg.to_toml().as_bytes())?;
        write_atomic(
            &run.path("tune.json"),
            serde_json::to_string_pretty(opts)?.as_bytes(),
        )?;
        let params = registry::Params::default();
        let spec = Spec {
            popsize: opts.popsize,
            sigma: opts.sigma0,
            seed: opts.seed,
            params: &params,
        };
        let es = new(knobs.start(), &spec).map_err(|e| anyhow::anyhow!(e))?;
        let prog = Progress {
            iterations_done: 0,
            search_file: String::new(),
            best_validation: None,
            best_iteration: 0,
            log: Vec::new(),
        };
        (es, prog)
    };
    let bench = Bench {
        cfg,
        start: &start,
        knobs: &knobs,
        driver: &driver,
    };
    let val_seeds: Vec<u64> = (0..opts.validate_episodes as u64)
        .map(|e| episode_seed(SeedDomain::Validation, opts.seed, 0, e))
        .collect();
    write_log(&run, &prog.log)?;
    let steps_done = |log: &[LogRow]| log.iter().map(|r| r.sim_steps).sum::<u64>();
    while prog.iterations_done < opts.iterations
        && (opts.max_sim_steps == 0 || steps_done(&prog.log) < opts.max_sim_steps)
    {
        let t0 = Instant::now();
        let it = prog.iterations_done + 1;
        let cands = es.ask();
        let seeds: Vec<u64> = (0..opts.episodes as u64)
            .map(|e| episode_seed(SeedDomain::Train, opts.seed, it as u64, e))
            .collect();
        let stats = bench.score(&cands, &seeds)?;
        let returns: Vec<f64> = stats
            .iter()
            .map(|s| mean(s.iter().map(|e| priced(e, opts.contact_cost))))
            .collect();
        es.tell(&returns.iter().map(|r| -r).collect::<Vec<_>>())
            .map_err(|e| anyhow::anyhow!(e))?;
        let mut sim_steps: u64 = stats.iter().flatten().map(|s| s.steps as u64).sum();
        let last = it == opts.iterations
            || (opts.max_sim_steps > 0 && steps_done(&prog.log) + sim_steps >= opts.max_sim_steps);
        let (mut val_success, mut val_return) = (f64::NAN, f64::NAN);
        if it % opts.validate_every == 0 || (last && prog.best_validation.is_none()) {
            let mean_knobs = es.mean().to_vec();
            let v = bench.score(std::slice::from_ref(&mean_knobs), &val_seeds)?;
            let v = &v[0];
            sim_steps += v.iter().map(|s| s.steps as u64).sum::<u64>();
            let score = (
                mean(v.iter().map(|s| s.success as u8 as f64)),
                mean(v.iter().map(|s| priced(s, opts.contact_cost))),
            );
            if prog.best_validation.is_none_or(|b| score > b) {
                prog.best_validation = Some(score);
                prog.best_iteration = it;
                let what = format!(
                    "forage fuzzy tune: the mean of generation {it}, validation success {:.1} %, return {:.1} (policy {})",
                    100.0 * score.0,
                    score.1,
                    opts.policy
                );
                write_atomic(
                    &run.path("best.fll"),
                    fll_file(&knobs.apply(&start, &mean_knobs), &what).as_bytes(),
                )?;
            }
            (val_success, val_return) = prog.best_validation.expect("just set");
        }
        let all: Vec<&EpisodeStats> = stats.iter().flatten().collect();
        let row = LogRow {
            iteration: it,
            mean_reward: mean(returns.iter().copied()),
            max_reward: returns.iter().copied().fold(f64::NEG_INFINITY, f64::max),
            success_rate: mean(all.iter().map(|s| s.success as u8 as f64)),
            sim_steps,
            wall_seconds: wall_seconds(t0),
            val_success,
            val_return,
        };
        prog.log.push(row.clone());
        prog.iterations_done = it;
        run.checkpoint_search(es.as_ref(), it, &mut prog, |p| &mut p.search_file)?;
        let what = format!("forage fuzzy tune: the mean after generation {it}");
        write_atomic(
            &run.path("mean.fll"),
            fll_file(&knobs.apply(&start, es.mean()), &what).as_bytes(),
        )?;
        write_log(&run, &prog.log)?;
        progress(&row);
    }
    Ok(prog.log)
}
