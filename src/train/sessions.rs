//! Independent training sessions, and shipping the best of them.
//!
//! The paper presents "the best training result" of several CMA-ES sessions
//! (its Figures 4 and 6), and one session's outcome here depends strongly on its
//! seed. `forage train` therefore runs `sessions` independent runs, each a
//! complete run folder of its own (`session-K/`), and ships as `best.json` the
//! session winner that scores best on selection episodes no session trained or
//! validated on, and that `forage eval` never uses.
//!
//! Session 1 uses the run seed itself (so one session is exactly the plain run);
//! later sessions' seeds are hashed from (run seed, session), so adding sessions
//! never changes earlier ones, and a killed run resumes session by session.
use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};

use super::checkpoint::{final_pick, finished, read_options};
use super::es_loop::train_on;
use super::observer::{InSession, Observer, SessionsChart};
use super::options::TrainOptions;
use super::randomize::EnvSource;
use super::run::{read_log, write_atomic, write_csv};
use super::score::{better_validation, score_on, success_and_return};
use super::team::{from_root, Solo, Team};
use crate::config::Config;
use crate::episode::{episode_seed, SeedDomain};
use crate::policy::PolicyFile;

/// Sessions of `forage train --preset paper` (the default of `forage train`
/// until issue #17: 3 until session 6, then 5, raised after the 3-session run
/// had come out at 74 %, docs/DESIGN-DECISIONS.md). The default now trains
/// one session.
pub const PAPER_SESSIONS: usize = 5;

/// Group index of the selection episodes in the validation seed domain
/// (0 and 1 are a session's own validation and finalist re-validation).
const SELECTION_GROUP: u64 = 2;

/// The seed of session `k` (1-based) of a run with seed `seed`.
pub fn session_seed(seed: u64, k: usize) -> u64 {
    if k <= 1 {
        seed
    } else {
        episode_seed(SeedDomain::Session, seed, k as u64, 0)
    }
}

/// The run folder of session `k` inside `out`.
pub fn session_dir(out: &Path, k: usize) -> PathBuf {
    out.join(format!("session-{k}"))
}

/// One session's winner, scored on the common selection episodes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionScore {
    /// Session (1-based).
    pub session: usize,
    /// Its run seed.
    pub seed: u64,
    /// Iteration its `best.json` comes from.
    pub iteration: usize,
    /// Its own finalist re-validation success, if it ran one.
    pub revalidation_success: Option<f64>,
    /// Success rate on the selection episodes.
    pub success: f64,
    /// Mean return on the selection episodes.
    pub mean_return: f64,
}

/// What a multi-session run ended with.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionsOutcome {
    /// Every session's score, in session order (empty for a single session).
    pub scores: Vec<SessionScore>,
    /// Index into `scores` of the shipped session.
    pub winner: usize,
}

/// Train `sessions` independent sessions into `out` (or resume them) and ship
/// the best. With one session, `out` is the plain run folder.
pub fn train_sessions(
    cfg: &Config,
    opts: &TrainOptions,
    sessions: usize,
    out: &Path,
    resume: bool,
    obs: &mut dyn Observer,
) -> anyhow::Result<SessionsOutcome> {
    train_sessions_on(&Solo, cfg, opts, sessions, out, resume, obs)
}

/// [`train_sessions`] on the ranks of `team` (see [`train_on`]): each session
/// in turn on all of them.
pub fn train_sessions_on(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    sessions: usize,
    out: &Path,
    resume: bool,
    obs: &mut dyn Observer,
) -> anyhow::Result<SessionsOutcome> {
    if sessions == 0 {
        bail!("--sessions 0: expected at least one training session");
    }
    if sessions == 1 {
        train_on(team, cfg, opts, out, resume, obs)?;
        return Ok(SessionsOutcome {
            scores: Vec::new(),
            winner: 0,
        });
    }
    if opts.final_episodes == 0 {
        bail!("--sessions {sessions} needs --final-episodes > 0 to choose between the sessions");
    }
    if team.is_root() {
        std::fs::create_dir_all(out)
            .with_context(|| format!("cannot create `{}`", out.display()))?;
        if resume {
            crate::policy::remove_stale_temporaries(out);
        }
    }
    for k in 1..=sessions {
        run_session(team, cfg, opts, k, out, resume, obs)?;
    }
    finish(team, cfg, opts, sessions, out, obs)
}

/// Train (or resume) session `k` of the run in `out` into [`session_dir`].
fn run_session(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    k: usize,
    out: &Path,
    resume: bool,
    obs: &mut dyn Observer,
) -> anyhow::Result<()> {
    let dir = session_dir(out, k);
    let o = TrainOptions {
        seed: session_seed(opts.seed, k),
        ..opts.clone()
    };
    // A session not started yet starts fresh without a "no checkpoint" note.
    let resume_k = resume && dir.join("checkpoint.json").exists();
    train_on(
        team,
        cfg,
        &o,
        &dir,
        resume_k,
        &mut InSession { k, inner: obs },
    )?;
    Ok(())
}

/// Select the winner of the finished sessions and write the run folder's top
/// level: what a multi-session run ends with, in-process or [`select_sessions`].
fn finish(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    sessions: usize,
    out: &Path,
    obs: &mut dyn Observer,
) -> anyhow::Result<SessionsOutcome> {
    let outcome = select(team, cfg, opts, sessions, out)?;
    if team.is_root() {
        // Only now: a resume with another config fails in session 1 first.
        write_atomic(&out.join("config.toml"), cfg.to_toml().as_bytes())?;
        write_outcome(out, &outcome, opts.final_episodes, obs)?;
    }
    Ok(outcome)
}

/// `jobs.json` at the top of a run folder whose sessions run as separate jobs
/// (`forage train --session K`): what `forage select` needs besides the
/// sessions' own folders.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Jobs {
    /// Sessions of the run.
    sessions: usize,
    /// The run seed (session 1's seed; the others' are derived from it).
    seed: u64,
}

/// The name of the file of [`Jobs`].
const JOBS_FILE: &str = "jobs.json";

/// Train (or resume) session `k` alone of a `sessions`-session run in `out`,
/// exactly as the in-process run trains it (same folder, seed and files), so
/// that sessions can run as separate jobs (a SLURM array); `forage select`
/// ([`select_sessions`]) then ships the winner. On the ranks of `team`
/// like [`train_sessions_on`].
// train_sessions_on's seven arguments plus the session: a struct for them
// would be used by this one call.
#[allow(clippy::too_many_arguments)]
pub fn train_session(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    sessions: usize,
    k: usize,
    out: &Path,
    resume: bool,
    obs: &mut dyn Observer,
) -> anyhow::Result<()> {
    if sessions < 2 {
        bail!(
            "--session needs --sessions N with N >= 2 (got {sessions}): one session is a plain run"
        );
    }
    if k == 0 || k > sessions {
        bail!("--session {k}: expected 1..={sessions} (--sessions {sessions})");
    }
    if opts.final_episodes == 0 {
        bail!("--sessions {sessions} needs --final-episodes > 0 to choose between the sessions");
    }
    let jobs = Jobs {
        sessions,
        seed: opts.seed,
    };
    let path = out.join(JOBS_FILE);
    // Every job writes the same record (atomically, so concurrent jobs are
    // safe); a job of another run in the same folder is refused.
    if let Some(old) = read_jobs(out)? {
        if old != jobs {
            bail!(
                "{}: this run folder holds a run of {} sessions with seed {}, not {} with seed {}",
                path.display(),
                old.sessions,
                old.seed,
                sessions,
                opts.seed
            );
        }
    } else if team.is_root() {
        std::fs::create_dir_all(out)
            .with_context(|| format!("cannot create `{}`", out.display()))?;
        write_atomic(&path, serde_json::to_string_pretty(&jobs)?.as_bytes())?;
    }
    run_session(team, cfg, opts, k, out, resume, obs)
}

/// `jobs.json` of a run folder, if it has one.
fn read_jobs(out: &Path) -> anyhow::Result<Option<Jobs>> {
    let path = out.join(JOBS_FILE);
    if !path.exists() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    Ok(Some(
        serde_json::from_str(&text).with_context(|| format!("{}", path.display()))?,
    ))
}

/// `forage select RUN_DIR`: choose the winner of a multi-session run whose
/// sessions have all finished, exactly as the in-process run does, and write
/// the same top-level files (`best.json`, `sessions.csv`, ...). The sessions
/// and the run seed come from `jobs.json` (written by `--session K`), else
/// from the `session-K` folders present and session 1's seed. Every session
/// must have the same config and options but its seed.
pub fn select_sessions(
    team: &dyn Team,
    out: &Path,
    obs: &mut dyn Observer,
) -> anyhow::Result<SessionsOutcome> {
    let (sessions, seed) = match read_jobs(out)? {
        Some(j) => (j.sessions, j.seed),
        None => {
            let n = (1..)
                .take_while(|&k| session_dir(out, k).join("train.json").exists())
                .count();
            if n < 2 {
                bail!(
                    "{}: not a multi-session run folder (no {JOBS_FILE}, and {} session-K folders with a train.json)",
                    out.display(),
                    n
                );
            }
            (n, read_options(&session_dir(out, 1))?.seed)
        }
    };
    let mut first: Option<(Config, TrainOptions)> = None;
    for k in 1..=sessions {
        let dir = session_dir(out, k);
        if !dir.join("train.json").exists() {
            bail!(
                "{}: session {k} of {sessions} has not started (run `forage train --session {k}` first)",
                dir.display()
            );
        }
        let cfg = Config::load(&dir.join("config.toml"))?;
        let o = read_options(&dir)?;
        if o.seed != session_seed(seed, k) {
            bail!(
                "{}: seed {} is not session {k}'s seed {} of a run with seed {seed}",
                dir.display(),
                o.seed,
                session_seed(seed, k)
            );
        }
        if !finished(&dir, &o)? {
            bail!(
                "{}: session {k} has not finished (resume it with `forage train --session {k} --resume`)",
                dir.display()
            );
        }
        let run_opts = TrainOptions { seed, ..o };
        match &first {
            None => first = Some((cfg, run_opts)),
            Some((c0, o0)) => {
                if *o0 != run_opts {
                    bail!(
                        "{}: session {k} was trained with other options than session 1",
                        dir.display()
                    );
                }
                if *c0 != cfg {
                    bail!(
                        "{}: session {k}'s config.toml differs from session 1's",
                        dir.display()
                    );
                }
            }
        }
    }
    let (cfg, opts) = first.expect("at least two sessions");
    finish(team, &cfg, &opts, sessions, out, obs)
}

/// Score every session's `best.json` on the common selection episodes.
fn select(
    team: &dyn Team,
    cfg: &Config,
    opts: &TrainOptions,
    sessions: usize,
    out: &Path,
) -> anyhow::Result<SessionsOutcome> {
    let envs = EnvSource::new(cfg, opts.randomize.as_ref())?;
    let net = opts.network(crate::driver::policy_io(cfg));
    let winners = session_winners(team, sessions, out)?;
    let params: Vec<Vec<f64>> = winners.iter().map(|w| w.params.clone()).collect();
    let seeds: Vec<u64> = (0..opts.final_episodes as u64)
        .map(|e| episode_seed(SeedDomain::Validation, opts.seed, SELECTION_GROUP, e))
        .collect();
    let stats = score_on(team, &envs, &net, &params, &seeds)?;
    let mut scores = Vec::with_capacity(sessions);
    for (i, (w, st)) in winners.iter().zip(&stats).enumerate() {
        let k = i + 1;
        let (success, mean_return) = success_and_return(st);
        scores.push(SessionScore {
            session: k,
            seed: session_seed(opts.seed, k),
            iteration: w.iteration,
            revalidation_success: w.revalidation_success,
            success,
            mean_return,
        });
    }
    let mut winner = 0;
    for (i, s) in scores.iter().enumerate() {
        let w = &scores[winner];
        if better_validation((s.success, s.mean_return), (w.success, w.mean_return)) {
            winner = i;
        }
    }
    Ok(SessionsOutcome { scores, winner })
}

/// What selection needs of one session's winner.
struct SessionWinner {
    params: Vec<f64>,
    iteration: usize,
    revalidation_success: Option<f64>,
}

/// Every session's winner, read by rank 0 and sent to the others (so that no
/// rank but 0 reads what rank 0 has just written, whatever the file system).
fn session_winners(
    team: &dyn Team,
    sessions: usize,
    out: &Path,
) -> anyhow::Result<Vec<SessionWinner>> {
    // Per session: iteration, revalidation (bits, or u64::MAX for none), n, params.
    let mut words = Vec::new();
    if team.is_root() {
        for k in 1..=sessions {
            let dir = session_dir(out, k);
            let file = PolicyFile::load(dir.join("best.json"))?;
            let reval = final_pick(&dir)?.map(|f| f.success);
            words.push(file.metadata["iteration"].as_u64().unwrap_or(0));
            words.push(reval.map_or(u64::MAX, f64::to_bits));
            words.push(file.params.len() as u64);
            words.extend(file.params.iter().map(|x| x.to_bits()));
        }
    }
    let words = from_root(team, &words)?;
    let mut rest = words.as_slice();
    let mut winners = Vec::with_capacity(sessions);
    for _ in 0..sessions {
        let n = rest[2] as usize;
        winners.push(SessionWinner {
            iteration: rest[0] as usize,
            revalidation_success: (rest[1] != u64::MAX).then(|| f64::from_bits(rest[1])),
            params: rest[3..3 + n].iter().map(|&b| f64::from_bits(b)).collect(),
        });
        rest = &rest[3 + n..];
    }
    Ok(winners)
}

/// One row of `sessions.csv`.
#[derive(Serialize)]
struct SessionRow {
    session: usize,
    seed: u64,
    iteration: usize,
    #[serde(serialize_with = "forage_env::csv_fields::display_opt")]
    revalidation_success: Option<f64>,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    selection_success: f64,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    selection_mean_return: f64,
    chosen: bool,
}

/// `sessions.csv`, `sessions.png`, and the winner's `best.json`, `log.csv` and `curve.png` at
/// the top of the run folder.
fn write_outcome(
    out: &Path,
    o: &SessionsOutcome,
    episodes: usize,
    obs: &mut dyn Observer,
) -> anyhow::Result<()> {
    let rows: Vec<SessionRow> = o
        .scores
        .iter()
        .enumerate()
        .map(|(i, s)| SessionRow {
            session: s.session,
            seed: s.seed,
            iteration: s.iteration,
            revalidation_success: s.revalidation_success,
            selection_success: s.success,
            selection_mean_return: s.mean_return,
            chosen: i == o.winner,
        })
        .collect();
    write_csv(&out.join("sessions.csv"), &rows)?;
    let w = &o.scores[o.winner];
    let dir = session_dir(out, w.session);
    let mut best = PolicyFile::load(dir.join("best.json"))?;
    best.metadata["selection"] = serde_json::json!({
        "session": w.session,
        "sessions": o.scores.len(),
        "episodes": episodes,
        "success_rate": w.success,
        "mean_return": w.mean_return,
        "scores": o.scores,
    });
    best.save(out.join("best.json"))?;
    obs.sessions(&sessions_chart(out, o)?)?;
    for name in ["log.csv", "curve.png"] {
        let from = dir.join(name);
        if name == "curve.png" && !from.exists() {
            // Drawn by the observer that ran the session, if it draws.
            continue;
        }
        let bytes =
            std::fs::read(&from).with_context(|| format!("cannot read {}", from.display()))?;
        write_atomic(&out.join(name), &bytes)?;
    }
    Ok(())
}

/// `sessions.png`'s data: every session's mean reward per iteration (a
/// trailing 10-iteration mean, so the lines can be told apart), the
/// run-to-run spread at a glance.
fn sessions_chart(out: &Path, o: &SessionsOutcome) -> anyhow::Result<SessionsChart> {
    let mut series = Vec::new();
    for (i, s) in o.scores.iter().enumerate() {
        let rows = read_log(&session_dir(out, s.session).join("log.csv"))?;
        let pts: Vec<(f64, f64)> = (0..rows.len())
            .map(|k| {
                let w = &rows[k.saturating_sub(9)..=k];
                (
                    rows[k].iteration as f64,
                    w.iter().map(|r| r.mean_reward).sum::<f64>() / w.len() as f64,
                )
            })
            .collect();
        let chosen = if i == o.winner { ", shipped" } else { "" };
        series.push((
            format!(
                "session {}: {:.0} % on selection{chosen}",
                s.session,
                100.0 * s.success
            ),
            pts,
        ));
    }
    Ok(SessionsChart {
        path: out.join("sessions.png"),
        series,
        title: "CMA-ES sessions: mean reward per iteration (10-iteration mean)".into(),
    })
}
