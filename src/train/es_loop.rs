//! The loop every ask/tell strategy of the registry runs in (CMA-ES, the
//! paper's method, full or sep; OpenAI-ES; PGPE; SNES): ask, score every
//! candidate on its episodes, tell; validation, the archive of finalists,
//! checkpoints after every iteration and resume.
//!
//! By default every candidate of an iteration is scored on the same episodes
//! (common random numbers); without them, each candidate (or each mirrored
//! pair) gets episodes of its own. Seeds come from (run seed, iteration,
//! episode index) only, so the result does not depend on the number of
//! threads, and a resumed run continues exactly where the killed one stopped.
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context};

use super::checkpoint::{read_options, read_progress, Progress};
use super::finalists;
use super::observer::{Curve, Observer};
use super::options::{policy_file, Covariance, TrainOptions};
use super::randomize::EnvSource;
use super::run::{check_resumable, mean_or, wall_seconds, write_atomic, write_log, LogRow, RunDir};
use super::score::{better_validation, score_each_on, score_on, success_and_return};
use super::team::{agree, hash_f64s, Solo, Team};
use crate::config::Config;
use crate::episode::{episode_seed, SeedDomain};
use crate::learn::registry::{LoadSearch, NewSearch, Runs, Spec};
use crate::learn::search::remove_state_files;
use crate::learn::Search;
use crate::policy::{Mlp, PolicyFile};
use crate::task::EpisodeStats;

/// Train (or resume) into `out`; returns the log.
pub fn train(
    cfg: &Config,
    opts: &TrainOptions,
    out: &Path,
    resume: bool,
    obs: &mut dyn Observer,
) -> anyhow::Result<Vec<LogRow>> {
    train_on(&Solo, cfg, opts, out, resume, obs)
}

/// [`train`] on the ranks of `team` (every rank calls it with the same
/// arguments): each generation's and validation's episodes are split between
/// the ranks and their results gathered, every rank runs the same optimiser
/// (checked after every generation), and rank 0 alone writes the run folder.
/// The result is the one-process run's, bit for bit, for any number of
/// ranks, and a run killed on one number of ranks resumes on any other. On
/// resume every rank reads the checkpoint, so `out` must be on a file system
/// they all see.
pub fn train_on(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    out: &Path,
    resume: bool,
    obs: &mut dyn Observer,
) -> anyhow::Result<Vec<LogRow>> {
    let root = team.is_root();
    if opts.iterations == 0 {
        bail!("--iterations 0: a run needs at least one iteration to have a policy to ship");
    }
    let run = RunDir {
        dir: out.to_path_buf(),
    };
    if root {
        std::fs::create_dir_all(out)
            .with_context(|| format!("cannot create `{}`", out.display()))?;
    }
    if opts.algorithm().cma.is_none() && opts.cma != Covariance::Full {
        bail!(
            "the covariance (--cma) is CMA-ES's: it does not apply to {}",
            opts.label()
        );
    }
    let Runs::AskTell { new, load, .. } = opts.algorithm().runs else {
        bail!("{} is not an evolution strategy", opts.label());
    };
    let net = opts.network(crate::driver::policy_io(cfg));
    let prog_path = run.path("checkpoint.json");
    let (mut es, mut prog) = if resume && prog_path.exists() {
        match resumed(team, cfg, opts, &run, load)? {
            Start::Go(es, prog) => (es, *prog),
            Start::Finished(log) => return Ok(log),
        }
    } else {
        fresh(team, cfg, opts, &run, resume, new)?
    };
    let envs = EnvSource::new(cfg, opts.randomize.as_ref())?;
    agree(
        team,
        hash_f64s(es.mean()),
        "the optimiser's mean at the start",
    )?;
    if root {
        write_log(&run, &prog.log)?;
    }
    let steps_done = |log: &[LogRow]| log.iter().map(|r| r.sim_steps).sum::<u64>();
    // Read from the log and the validations already made, so a resumed run
    // ends where the uninterrupted one did.
    while !prog.search_over(opts) {
        let t0 = Instant::now();
        let it = prog.iterations_done + 1;
        let cands = es.ask();
        let n_ep = opts.episodes as u64;
        let seeds: Vec<Vec<u64>> = (0..cands.len())
            .map(|c| {
                let g = episode_group(opts, es.mirrored(), c);
                (0..n_ep)
                    .map(|e| episode_seed(SeedDomain::Train, opts.seed, it as u64, g * n_ep + e))
                    .collect()
            })
            .collect();
        let stats = score_each_on(team, &envs, &net, &cands, &seeds)?;
        let returns: Vec<f64> = stats
            .iter()
            .map(|eps| mean(eps.iter().map(|s| s.ret)))
            .collect();
        let fitness: Vec<f64> = returns.iter().map(|r| -r).collect();
        es.tell(&fitness).map_err(|e| anyhow::anyhow!(e))?;
        agree(
            team,
            hash_f64s(es.mean()),
            &format!("the optimiser's mean after generation {it}"),
        )?;
        let (bi, &br) = returns
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            .expect("population is not empty");
        if opts.validate_every == 0 && br > prog.best_fitness {
            prog.best_fitness = br;
            prog.best_params = cands[bi].clone();
            prog.best_iteration = it;
            if root {
                policy_file(&net, &cands[bi], cfg, opts, it, br).save(run.path("best.json"))?;
            }
        }
        let (mut val_success, mut val_return) = (f64::NAN, f64::NAN);
        // A run shorter than one validation period still validates once, at its
        // last iteration, so it ships a validated best.json like any other run
        // (docs/DESIGN-DECISIONS.md, "A run that ends before its first validation").
        let budget_spent = opts.max_sim_steps > 0
            && steps_done(&prog.log) + stats.iter().flatten().map(|s| s.steps as u64).sum::<u64>()
                >= opts.max_sim_steps;
        let last_chance = (it == opts.iterations || budget_spent) && prog.best_validation.is_none();
        if opts.validate_every > 0 && (it % opts.validate_every == 0 || last_chance) {
            let ctx = Ctx {
                team,
                cfg,
                opts,
                run: &run,
                envs: &envs,
                net: &net,
            };
            validate(&ctx, &mut prog, es.mean(), &cands[bi], it)?;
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
            wall_seconds: wall_seconds(t0),
            val_success,
            val_return,
        };
        prog.log.push(row.clone());
        prog.iterations_done = it;
        prog.final_pick = None;
        if prog.restarts < opts.restarts && collapsed(&prog.log[prog.search_since..]) {
            prog.restarts += 1;
            prog.search_since = prog.log.len();
            let spec = Spec {
                popsize: opts.popsize << prog.restarts,
                sigma: opts.sigma0,
                seed: opts.seed.wrapping_add(prog.restarts as u64),
                params: &opts.es,
            };
            es = new(prog.best_params.clone(), &spec).map_err(|e| anyhow::anyhow!(e))?;
            if root {
                tracing::info!(
                    "{}: generation {it}: the search collapsed; restart {} from the best validated \
                     policy (generation {}) with a population of {}",
                    out.display(),
                    prog.restarts,
                    prog.best_iteration,
                    spec.popsize
                );
            }
        }
        if root {
            run.checkpoint_search(es.as_ref(), it, &mut prog, |p| &mut p.cma_file)?;
            policy_file(&net, es.mean(), cfg, opts, it, f64::NAN).save(run.path("mean.json"))?;
            write_log(&run, &prog.log)?;
            if it % 10 == 0 {
                obs.curve(&curve(&run, &prog, opts))?;
            }
        }
        if root {
            tracing::debug!(
                "{}: iteration {it}: {} candidates, {} macro steps, {:.2} s, validation success {}",
                out.display(),
                cands.len(),
                row.sim_steps,
                row.wall_seconds,
                if val_success.is_nan() {
                    "-".to_string()
                } else {
                    format!("{:.0} %", 100.0 * val_success)
                }
            );
        }
        obs.iteration(1, &row, it);
    }
    if prog.final_pick.is_none() && opts.final_episodes > 0 && !prog.finalists.is_empty() {
        let (win, w) = finalists::revalidate(team, &run, &envs, &net, cfg, opts, &prog.finalists)?;
        prog.best_params = prog.finalists[win].params.clone();
        prog.best_iteration = w.iteration;
        prog.best_fitness = w.mean_return;
        prog.final_pick = Some(w);
        if root {
            write_atomic(&prog_path, serde_json::to_string(&prog)?.as_bytes())?;
        }
    }
    if !root {
        return Ok(prog.log);
    }
    if !prog.log.is_empty() {
        obs.curve(&curve(&run, &prog, opts))?;
    }
    if !opts.keep_checkpoints {
        // The record first, then the files: a kill in between leaves files that
        // nothing names (harmless), never a record naming missing files.
        prog.checkpoints_removed = true;
        write_atomic(&prog_path, serde_json::to_string(&prog)?.as_bytes())?;
        remove_state_files(&run.dir);
    }
    Ok(prog.log)
}

/// The episode group of candidate `c`: 0 for all with common random numbers,
/// else the candidate's own, or its mirrored pair's.
fn episode_group(opts: &TrainOptions, mirrored: bool, c: usize) -> u64 {
    if opts.crn {
        0
    } else if opts.pair_episodes && mirrored {
        (c / 2) as u64
    } else {
        c as u64
    }
}

/// Group index (in the validation seed domain) of the fresh validation
/// episodes of iteration `it` under `TrainOptions::reevaluate`: far above the
/// groups 0 (regular validation), 1 (finalists) and 2 (session selection).
fn reevaluation_group(it: usize) -> u64 {
    1_000_000 + it as u64
}

/// The run's training curve as it stands, with the iteration `best.json`
/// comes from marked.
fn curve(run: &RunDir, prog: &Progress, opts: &TrainOptions) -> Curve {
    Curve {
        path: run.path("curve.png"),
        points: prog
            .log
            .iter()
            .map(|r| (r.iteration as f64, r.mean_reward, r.max_reward))
            .collect(),
        validation: super::run::validation_points(&prog.log),
        marker: prog.best_marker().map(|(it, label)| (it as f64, label)),
        title: format!("{}: reward per iteration", opts.algorithm().title),
    }
}

/// Mean of some values (0 when there are none).
fn mean(v: impl Iterator<Item = f64>) -> f64 {
    mean_or(v, 0.0)
}

/// Generations a collapse is judged over (a moving average of training success).
const COLLAPSE_WINDOW: usize = 10;

/// Whether the search whose log rows are `rows` has collapsed: its training
/// success over the last [`COLLAPSE_WINDOW`] generations below a quarter of
/// its best over any such window, that best at least 20 % (seed 3 of the
/// default's study: 75 % at 3.8 M macro steps, 0 % by 5 M).
fn collapsed(rows: &[LogRow]) -> bool {
    if rows.len() < COLLAPSE_WINDOW {
        return false;
    }
    let avg = |w: &[LogRow]| mean(w.iter().map(|r| r.success_rate));
    let best = rows.windows(COLLAPSE_WINDOW).map(avg).fold(0.0, f64::max);
    let now = avg(&rows[rows.len() - COLLAPSE_WINDOW..]);
    best >= 0.2 && now < best / 4.0
}

/// How a resumed run starts: from its checkpoint, or finished already.
enum Start {
    /// Continue from this state.
    Go(Box<dyn Search>, Box<Progress>),
    /// Every file of the run is in place: its log.
    Finished(Vec<LogRow>),
}

/// The state of the run in `run` after its last checkpoint, once its options
/// and config are the ones asked for.
fn resumed(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    run: &RunDir,
    load: LoadSearch,
) -> anyhow::Result<Start> {
    let out = run.dir.as_path();
    let stored = read_options(out)?;
    let same = TrainOptions {
        iterations: opts.iterations,
        keep_checkpoints: opts.keep_checkpoints,
        ..stored.clone()
    } == *opts;
    check_resumable(out, same, &stored, cfg)?;
    let prog = read_progress(out)?;
    // Every rank must start from the same checkpoint (one call in each branch).
    agree(team, prog.iterations_done as u64 + 1, "the iterations done")?;
    if prog.checkpoints_removed {
        if prog.search_over(opts) {
            // Finished: every file of the run is in place; nothing to do.
            return Ok(Start::Finished(prog.log));
        }
        bail!(
            "{}: cannot extend the run to {} iterations: it finished at {} and its \
             optimiser state was deleted then (train with --keep-checkpoints to be \
             able to extend a finished run)",
            out.display(),
            opts.iterations,
            prog.iterations_done
        );
    }
    // The strategies' errors name the file already.
    let es = load(&run.path(&prog.cma_file)).map_err(|e| anyhow::anyhow!(e))?;
    Ok(Start::Go(es, Box::new(prog)))
}

/// A new run: `config.toml` and `train.json` written, the network
/// initialised (or read from `--init`), the strategy built at it.
fn fresh(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    run: &RunDir,
    resume: bool,
    new: NewSearch,
) -> anyhow::Result<(Box<dyn Search>, Progress)> {
    agree(team, 0, "the iterations done")?;
    if resume && team.is_root() {
        tracing::warn!(
            "note: no checkpoint in {}, starting a new run",
            run.dir.display()
        );
    }
    if team.is_root() {
        write_atomic(&run.path("config.toml"), cfg.to_toml().as_bytes())?;
        write_atomic(
            &run.path("train.json"),
            serde_json::to_string_pretty(opts)?.as_bytes(),
        )?;
    }
    let io = crate::driver::policy_io(cfg);
    let net = opts.network(io);
    let sizes = opts.sizes(io);
    let mut mlp = net.clone();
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
    let spec = Spec {
        popsize: opts.popsize,
        sigma: opts.sigma0,
        seed: opts.seed,
        params: &opts.es,
    };
    let es = new(mlp.flat().to_vec(), &spec).map_err(|e| anyhow::anyhow!(e))?;
    Ok((es, Progress::fresh(mlp.flat().to_vec())))
}

/// What a validation needs of the run.
struct Ctx<'a> {
    team: &'a dyn Team,
    cfg: &'a Config,
    opts: &'a TrainOptions,
    run: &'a RunDir,
    envs: &'a EnvSource,
    net: &'a Mlp,
}

/// Validate the distribution's `mean` and the iteration's best candidate
/// `cand` (and, under `reevaluate`, the incumbent again) on held-out
/// episodes: offer them to the finalists and keep the better as `best.json`.
fn validate(
    c: &Ctx,
    prog: &mut Progress,
    mean: &[f64],
    cand: &[f64],
    it: usize,
) -> anyhow::Result<()> {
    let group = if c.opts.reevaluate {
        reevaluation_group(it)
    } else {
        0
    };
    let vseeds: Vec<u64> = (0..c.opts.validate_episodes as u64)
        .map(|e| episode_seed(SeedDomain::Validation, c.opts.seed, group, e))
        .collect();
    let mut pair = vec![mean.to_vec(), cand.to_vec()];
    let incumbent = c.opts.reevaluate && prog.best_validation.is_some();
    if incumbent {
        pair.push(prog.best_params.clone());
    }
    let vstats = score_on(c.team, c.envs, c.net, &pair, &vseeds)?;
    if incumbent {
        // Pool the incumbent's new episodes with its earlier ones.
        let (old, n_old) = (prog.best_validation.expect("incumbent"), prog.best_episodes);
        let new = success_and_return(&vstats[2]);
        let n_new = vseeds.len();
        let w = |a: f64, b: f64| (a * n_old as f64 + b * n_new as f64) / (n_old + n_new) as f64;
        let pooled = (w(old.0, new.0), w(old.1, new.1));
        prog.best_validation = Some(pooled);
        prog.best_episodes = n_old + n_new;
        prog.best_fitness = pooled.1;
        let best = prog.best_params.clone();
        finalists::rescore(&mut prog.finalists, c.opts.finalists, &best, pooled);
    }
    for (params, st) in pair.iter().zip(&vstats).take(2) {
        let v = success_and_return(st);
        finalists::offer(&mut prog.finalists, c.opts.finalists, it, params, v);
        let better = match prog.best_validation {
            None => true,
            Some(b) => better_validation(v, b),
        };
        if better {
            prog.best_validation = Some(v);
            prog.best_episodes = vseeds.len();
            prog.best_fitness = v.1;
            prog.best_params = params.clone();
            prog.best_iteration = it;
            if c.team.is_root() {
                policy_file(c.net, params, c.cfg, c.opts, it, v.1).save(c.run.path("best.json"))?;
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows(success: &[f64]) -> Vec<LogRow> {
        success
            .iter()
            .enumerate()
            .map(|(i, &s)| LogRow {
                iteration: i + 1,
                mean_reward: 0.0,
                max_reward: 0.0,
                success_rate: s,
                sim_steps: 1,
                wall_seconds: 0.0,
                val_success: f64::NAN,
                val_return: f64::NAN,
            })
            .collect()
    }

    #[test]
    fn a_search_collapses_when_its_success_falls_far_from_its_best() {
        let mut s = vec![0.8; 20];
        assert!(!collapsed(&rows(&s)), "steady");
        s.extend([0.0; 7]);
        assert!(
            !collapsed(&rows(&s)),
            "the last ten average 0.24: not below 0.8 / 4"
        );
        s.push(0.0);
        assert!(collapsed(&rows(&s)), "the last ten average 0.16 < 0.2");
        assert!(
            !collapsed(&rows(&[0.1; 30])),
            "never good: nothing to fall from"
        );
        let mut low = vec![0.15; 10];
        low.extend([0.0; 10]);
        assert!(!collapsed(&rows(&low)), "a best below 20 % is no collapse");
        assert!(!collapsed(&rows(&[0.9; 5])), "fewer rows than the window");
    }
}
