//! `forage train`: learn a formation policy with any algorithm of
//! `forage_learn`'s registry (the paper's CMA-ES, sep-CMA-ES, OpenAI-ES,
//! PGPE, SNES, PPO); its progress bar and charts come through the run's
//! [`Observer`](crate::train::Observer).
use std::path::{Path, PathBuf};

use clap::Args;

use super::common::SettingArgs;
use crate::learn::registry::{Algorithm, Defaults, Params, Runs};
use crate::progress::{with_threads, RunProgress};
use crate::render::training::Charts;
use crate::train::sessions::{
    session_dir, train_session, train_sessions_on, SessionsOutcome, PAPER_SESSIONS,
};
use crate::train::team::{with_team, Team};
use crate::train::{
    Covariance, PpoTrainOptions, TrainMeter, TrainOptions, DEFAULT_ITERATIONS, UNLIMITED_ITERATIONS,
};

/// The defaults of the run, the one place they are written (`TrainOptions::default`).
fn cma() -> TrainOptions {
    TrainOptions::default()
}

/// The PPO defaults, the one place they are written (`PpoTrainOptions::default`).
fn ppo() -> PpoTrainOptions {
    PpoTrainOptions::default()
}

/// `what`, then the registry's default of every evolution strategy at the
/// paper's network, equal values grouped: "Default: 8 (sepcma, cmaes), ...",
/// so that no default is written twice.
fn defaults_help(what: &str, field: fn(&Defaults) -> String) -> String {
    let n = crate::policy::Mlp::count_params(&crate::train::PAPER_SIZES);
    let mut groups: Vec<(String, Vec<&str>)> = Vec::new();
    for a in crate::learn::registry::ask_tell() {
        let v = field(&a.defaults(n).expect("an ask/tell entry has defaults"));
        match groups.iter_mut().find(|g| g.0 == v) {
            Some(g) => g.1.push(a.name),
            None => groups.push((v, vec![a.name])),
        }
    }
    let list: Vec<String> = groups
        .iter()
        .map(|(v, names)| format!("{v} ({})", names.join(", ")))
        .collect();
    format!("{what} Default: {}.", list.join(", "))
}

/// Named settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// The paper's CMA-ES: full covariance, λ = 8, σ₀ = 0.1, 3 episodes per
    /// candidate, linear output, 600 iterations, 5 sessions (Figure 6; the
    /// default before issue #17); with --algo cmaes only.
    Paper,
}

/// `--output-activation` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputArg {
    /// Identity: the paper's network (the environment clips to ±1).
    Linear,
    /// tanh: every output squashed into (−1, 1).
    Tanh,
}

/// Arguments of `forage train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    #[command(flatten)]
    pub setting: SettingArgs,
    /// Run folder: config used, log.csv, checkpoints, best.json, mean.json, curve.png.
    #[arg(long, default_value = "runs/paper")]
    pub out: PathBuf,
    /// Iterations in total, counting those of a resumed run: generations or
    /// PPO updates. Default: no limit but --max-sim-steps for the evolution
    /// strategies; 600 with --preset paper and for PPO.
    #[arg(long)]
    pub iterations: Option<usize>,
    /// Run seed (network init, CMA-ES sampling, training episodes).
    #[arg(long, default_value_t = cma().seed)]
    pub seed: u64,
    /// Worker threads (0 = all cores); results do not depend on it.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Where stderr is not a terminal (nohup, SLURM, a pipe: the bar is hidden
    /// there), print one plain progress line every N iterations and at the end
    /// (0: only at the end). `-q` hides them.
    #[arg(long, value_name = "N", default_value_t = 10)]
    pub progress_every: u64,
    /// CMA-ES covariance: full (the paper's, the default of --algo cmaes) or
    /// sep (diagonal, = --algo sepcma).
    #[arg(long, value_enum)]
    pub cma: Option<Covariance>,
    /// Population size λ (defaults: the registry's).
    #[arg(long, help = defaults_help(
        "Population size λ (even for es, pgpe: mirrored pairs; snes: 4 + 3 ln n of the \
         network trained).",
        |d| d.popsize.to_string(),
    ))]
    pub popsize: Option<usize>,
    /// Initial step size (defaults: the registry's).
    #[arg(long, help = defaults_help(
        "Initial step size: CMA-ES's σ₀, OpenAI-ES's fixed σ, PGPE's and SNES's initial \
         standard deviation per parameter.",
        |d| d.sigma.to_string(),
    ))]
    pub sigma0: Option<f64>,
    /// Episodes per candidate per iteration (defaults: the registry's).
    #[arg(long, help = defaults_help(
        "Episodes per candidate per iteration.",
        |d| d.episodes.to_string(),
    ))]
    pub episodes: Option<usize>,
    /// Variance control: give each candidate episodes of its own instead of
    /// common random numbers (by default every candidate of an iteration
    /// plays the same episodes).
    #[arg(long)]
    pub no_crn: bool,
    /// With --no-crn: do not let the two candidates of a mirrored pair
    /// (es, pgpe) share their episodes.
    #[arg(long)]
    pub no_pair_episodes: bool,
    /// Variance control: every validation plays fresh episodes and re-scores
    /// the best validated policy so far on them (its score pooled over all
    /// its validation episodes), instead of the same episodes every time.
    #[arg(long)]
    pub reevaluate: bool,
    /// Stop once training has simulated this many macro steps (0 = no
    /// limit): equal budgets for comparisons. Default: 12000000 for the
    /// evolution strategies (about 5 minutes on 2 cores with the default
    /// strategy); 0 with --preset paper and for PPO.
    #[arg(long)]
    pub max_sim_steps: Option<u64>,
    /// Named settings (see --algo cmaes --preset paper).
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Validate the CMA-ES mean and the best candidate every N iterations on
    /// held-out episodes; best.json is the best validated policy (0 = off). A
    /// run with fewer iterations than N validates once, at its last iteration.
    #[arg(long, default_value_t = cma().validate_every)]
    pub validate_every: usize,
    /// Episodes per validation.
    #[arg(long, default_value_t = cma().validate_episodes)]
    pub validate_episodes: usize,
    /// Keep the best N validated policies; at the end, re-score them on
    /// --final-episodes fresh validation episodes and ship the winner as
    /// best.json (0 = the best single validation).
    #[arg(long, default_value_t = cma().finalists)]
    pub finalists: usize,
    /// Episodes of the finalists' re-validation.
    #[arg(long, default_value_t = cma().final_episodes)]
    pub final_episodes: usize,
    /// Stop early once a validation's success rate reaches this fraction
    /// (0 < x ≤ 1, e.g. 0.95), before the budget is spent; the finalists are
    /// re-scored as at any end. Default: spend the budget.
    #[arg(long)]
    pub target_success: Option<f64>,
    /// Restart the search at most N times when it collapses (its training
    /// success over 10 generations below a quarter of its best such
    /// average): from the best validated policy, σ₀ again, twice the
    /// population each time (IPOP). Default 0: never.
    #[arg(long, default_value_t = 0)]
    pub restarts: usize,
    /// Hidden layer widths, comma-separated (the paper: 64,64).
    #[arg(long, value_delimiter = ',', default_values_t = cma().hidden)]
    pub hidden: Vec<usize>,
    /// The output layer's activation: tanh (squashed into ±1, the default)
    /// or linear (the paper's network, the environment clips the actions to
    /// ±1; the default with --preset paper and for PPO).
    #[arg(long, value_enum)]
    pub output_activation: Option<OutputArg>,
    /// Train over a distribution of settings, e.g.
    /// `robots=2..10,box-size=0.1..0.4,box-mass=0.5..2` (drawn per episode).
    /// Components separated by `|` make a mixture, each equally likely
    /// (`A|A|robots=3..3,box-size=0.4..0.4`: a third of the episodes in that corner).
    #[arg(long)]
    pub randomize: Option<crate::train::Randomize>,
    /// Start from this policy's weights (fine-tuning) instead of a fresh network.
    #[arg(long)]
    pub init: Option<PathBuf>,
    /// Independent sessions (seeds derived from --seed; the first is
    /// --seed itself); best.json is the session winner that scores best on
    /// --final-episodes selection episodes none of them saw. The paper, too,
    /// reports its best training session. Default 1 (5 with --preset paper).
    #[arg(long)]
    pub sessions: Option<usize>,
    /// Run only session K (1..=--sessions) of the multi-session run in --out,
    /// exactly as the whole run would (same folder session-K/, same seed), so
    /// that sessions can run as separate jobs (a SLURM array,
    /// docs/CLUSTER.md); `forage select RUN_DIR` then ships the winner.
    #[arg(long, value_name = "K")]
    pub session: Option<usize>,
    /// Continue a killed run in --out from its last checkpoint (a finished
    /// run: nothing to do; more --iterations extend it only if it was trained
    /// with --keep-checkpoints).
    #[arg(long)]
    pub resume: bool,
    /// CMA-ES: keep the optimiser state files (checkpoint-*.cma,
    /// eigenbasis-*.cma; ~280 MB per session at the paper's network) when a
    /// session finishes. Without them a finished run cannot be extended with
    /// --resume --iterations N, only re-used as it is. A killed run keeps its
    /// state either way. (PPO's one small checkpoint is always kept.)
    #[arg(long)]
    pub keep_checkpoints: bool,
    /// Training algorithm (the registry, `forage_learn::registry`). --cma is
    /// CMA-ES only; --popsize, --sigma0, --episodes and the variance-control
    /// flags apply to the evolution strategies (not PPO); flags marked ES /
    /// PGPE / SNES / PPO are theirs only.
    #[arg(long, value_enum, default_value = "sepcma")]
    pub algo: Algorithm,
    /// ES and PPO: Adam's learning rate. Default: 0.01 (es), 3e-4 (ppo).
    #[arg(long)]
    pub lr: Option<f64>,
    /// The strategies' own flags, each default read from its options
    /// struct in forage-learn (boxed like the PPO ones).
    #[command(flatten)]
    pub es: Box<Params>,
    #[command(flatten)]
    pub ppo: Box<PpoArgs>,
}

/// The PPO flags of `forage train --algo ppo` (boxed: they would make every
/// command's arguments as large as these).
#[derive(Args, Debug)]
pub struct PpoArgs {
    /// PPO: whole episodes per update (the batch; each from reset).
    #[arg(long, default_value_t = ppo().ppo.episodes_per_update)]
    pub batch: usize,
    /// PPO: epochs over each batch.
    #[arg(long, default_value_t = ppo().ppo.update_epochs)]
    pub epochs: usize,
    /// PPO: minibatches per epoch.
    #[arg(long, default_value_t = ppo().ppo.num_minibatches)]
    pub minibatches: usize,
    /// PPO: entropy bonus coefficient.
    #[arg(long, default_value_t = ppo().ppo.ent_coef)]
    pub ent_coef: f64,
    /// PPO: initial log standard deviation of the Gaussian policy.
    #[arg(long, default_value_t = ppo().ppo.init_log_std)]
    pub init_log_std: f64,
    /// PPO: rewards are multiplied by this for learning (reported returns are unscaled).
    #[arg(long, default_value_t = ppo().ppo.reward_scale)]
    pub reward_scale: f64,
}

/// Run `forage train`.
pub fn run(a: TrainArgs) -> anyhow::Result<()> {
    let out = a.out.clone();
    let result = if let Runs::Ppo = a.algo.runs {
        run_ppo(a)
    } else {
        let cfg = a.setting.training_config()?;
        let opts = es_options(&a)?;
        let default_sessions = if a.preset == Some(Preset::Paper) {
            PAPER_SESSIONS
        } else {
            1
        };
        let sessions = a.sessions.unwrap_or(default_sessions);
        with_team(|team| run_es(team, &a, &cfg, &opts, sessions))
    };
    // A run stopped by its disk or its folder (full, read-only) has kept its
    // last checkpoint: say how to go on once the cause is removed.
    result.map_err(|e| match resumable_after(&e, &out) {
        true => e.context(format!(
            "run folder {0} (its last checkpoint is kept: once the cause is fixed, \
             `forage train --resume --out {0}` with the same options continues it)",
            out.display()
        )),
        false => e,
    })
}

/// Whether `e` is an OS error (a full disk, a read-only or vanished folder) of
/// a run whose folder holds a checkpoint. The strategies' typed errors carry
/// the OS error in their text, not as a source, so the text is what is read:
/// Rust prints every OS error as "... (os error N)".
fn resumable_after(e: &anyhow::Error, out: &Path) -> bool {
    let os = e.chain().any(|c| c.to_string().contains("(os error "));
    os && out.join("checkpoint.json").exists()
}

/// `forage train` with an evolution strategy, on the ranks of `team` (rank 0 prints).
fn run_es(
    team: &dyn Team,
    a: &TrainArgs,
    cfg: &crate::config::Config,
    opts: &TrainOptions,
    sessions: usize,
) -> anyhow::Result<()> {
    if let Some(k) = a.session {
        return run_one_session(team, a, cfg, opts, sessions, k);
    }
    let mut meter = TrainMeter::new(opts.iterations, opts.max_sim_steps);
    let pb = run_progress(team, meter.len(sessions), "train", a.progress_every);
    let t0 = std::time::Instant::now();
    let outcome = with_threads(a.threads, || {
        train_sessions_on(
            team,
            cfg,
            opts,
            sessions,
            &a.out,
            a.resume,
            &mut Charts(|k, row: &_, it| {
                pb.set(
                    meter.position(k, row, it),
                    format!(
                        "session {k}/{sessions}: {}",
                        progress_text(row.mean_reward, row.max_reward, row.success_rate)
                    ),
                );
            }),
        )
    })??;
    pb.finish();
    if !team.is_root() {
        return Ok(());
    }
    println!("run folder      {}", a.out.display());
    print_ranks(team, a.threads);
    print_limits(cfg, opts, sessions);
    if outcome.scores.is_empty() {
        print_final_pick(&a.out, a.final_episodes)?;
    } else {
        print_outcome(&a.out, &outcome, a.final_episodes);
    }
    println!("this session    {:.1} s wall", t0.elapsed().as_secs_f64());
    println!(
        "evaluate with   forage eval --policy {}",
        a.out.join("best.json").display()
    );
    Ok(())
}

/// What the run trained: strategy, engine and where it stopped.
fn print_limits(cfg: &crate::config::Config, opts: &TrainOptions, sessions: usize) {
    let each = if sessions > 1 { " per session" } else { "" };
    println!(
        "trained         {}, λ = {}, {} output, {} engine",
        opts.label(),
        opts.popsize,
        opts.output_activation.name(),
        cfg.world.physics.engine.name()
    );
    if opts.max_sim_steps > 0 && crate::train::run::budget_only(opts.iterations) {
        println!("budget          {} macro steps{each}", opts.max_sim_steps);
    } else if opts.max_sim_steps > 0 {
        println!(
            "limits          {} iterations or {} macro steps{each}",
            opts.iterations, opts.max_sim_steps
        );
    } else {
        println!("iterations      {}{each}", opts.iterations);
    }
}

/// A progress bar on rank 0, hidden on the others.
fn run_progress(team: &dyn Team, len: u64, what: &str, every: u64) -> RunProgress {
    let pb = RunProgress::new(len, what, every);
    if team.is_root() {
        pb
    } else {
        pb.silent()
    }
}

/// How the run was spread, when over more than one process.
fn print_ranks(team: &dyn Team, threads: usize) {
    if team.size() > 1 {
        let t = if threads == 0 {
            "all cores".to_string()
        } else {
            format!("{threads} thread(s)")
        };
        println!("ranks           {} MPI processes, {t} each", team.size());
    }
}

/// A success fraction of `n` episodes with its 95 % interval.
fn pct_ci(success: f64, n: usize) -> String {
    crate::episode::rate_with_ci((success * n as f64).round() as usize, n, 0)
}

/// The re-validation line of a single run folder, if it ran one.
fn print_final_pick(dir: &Path, final_episodes: usize) -> anyhow::Result<()> {
    if let Some(f) = crate::train::final_pick(dir)? {
        println!(
            "best.json       iteration {}: {} on {} re-validation episodes ({:.0} % on its validation)",
            f.iteration,
            pct_ci(f.success, final_episodes),
            final_episodes,
            100.0 * f.validation_success
        );
    }
    Ok(())
}

/// Every session's selection score and the winner: what a multi-session
/// `forage train` and `forage select` print.
pub fn print_outcome(out: &Path, outcome: &SessionsOutcome, final_episodes: usize) {
    for (i, s) in outcome.scores.iter().enumerate() {
        let reval = s.revalidation_success.map_or_else(String::new, |r| {
            format!(", {:.0} % re-validation", 100.0 * r)
        });
        println!(
            "session {:<7} seed {}, iteration {}{reval}: {} on {} selection episodes (mean return {:.1}){}",
            s.session,
            s.seed,
            s.iteration,
            pct_ci(s.success, final_episodes),
            final_episodes,
            s.mean_return,
            if i == outcome.winner { "  <- best.json" } else { "" }
        );
    }
    let w = &outcome.scores[outcome.winner];
    println!(
        "best.json       session {} ({}), copied with its log.csv and curve.png",
        w.session,
        session_dir(out, w.session).display()
    );
}

/// `forage train --session K`: one session of a multi-session run.
fn run_one_session(
    team: &dyn Team,
    a: &TrainArgs,
    cfg: &crate::config::Config,
    opts: &TrainOptions,
    sessions: usize,
    k: usize,
) -> anyhow::Result<()> {
    let mut meter = TrainMeter::new(opts.iterations, opts.max_sim_steps);
    let pb = run_progress(
        team,
        meter.len(1),
        &format!("train session {k}"),
        a.progress_every,
    );
    let t0 = std::time::Instant::now();
    with_threads(a.threads, || {
        train_session(
            team,
            cfg,
            opts,
            sessions,
            k,
            &a.out,
            a.resume,
            &mut one_session_bar(&pb, &mut meter),
        )
    })??;
    pb.finish();
    if !team.is_root() {
        return Ok(());
    }
    let dir = session_dir(&a.out, k);
    println!("run folder      {}", dir.display());
    print_ranks(team, a.threads);
    print_limits(cfg, opts, 1);
    print_final_pick(&dir, a.final_episodes)?;
    println!("this session    {:.1} s wall", t0.elapsed().as_secs_f64());
    println!(
        "then            forage select {}   (once all {sessions} sessions have finished)",
        a.out.display()
    );
    Ok(())
}

/// The evolution strategy's options from the flags: the algorithm's
/// defaults (`TrainOptions::defaults`), then what the flags override.
pub(crate) fn es_options(a: &TrainArgs) -> anyhow::Result<TrainOptions> {
    let algo = &a.algo;
    if !algo.is_ask_tell() {
        anyhow::bail!("--algo {}: not an evolution strategy", algo.name);
    }
    let paper = a.preset == Some(Preset::Paper);
    if paper {
        if algo.name != "cmaes" {
            anyhow::bail!("--preset paper is the paper's CMA-ES: use it with --algo cmaes");
        }
        if a.popsize.is_some()
            || a.sigma0.is_some()
            || a.episodes.is_some()
            || a.cma.is_some()
            || a.output_activation.is_some()
        {
            anyhow::bail!(
                "--preset paper fixes --popsize, --sigma0, --episodes, --cma and \
                 --output-activation: drop them"
            );
        }
    }
    if algo.name != "cmaes" && a.cma.is_some() {
        anyhow::bail!(
            "--cma is CMA-ES's covariance: use --algo cmaes --cma sep (or --algo sepcma)"
        );
    }
    if a.lr.is_some() && algo.name != "es" {
        anyhow::bail!("--lr is the learning rate of --algo es and --algo ppo");
    }
    let d = if paper {
        TrainOptions::paper()
    } else {
        TrainOptions::defaults(algo)
    };
    if let Some(t) = a.target_success {
        if !(t > 0.0 && t <= 1.0) {
            anyhow::bail!("--target-success {t}: expected a success rate in (0, 1], e.g. 0.95");
        }
        if a.validate_every == 0 {
            anyhow::bail!("--target-success stops on a validation: it needs --validate-every > 0");
        }
    }
    let max_sim_steps = a.max_sim_steps.unwrap_or(d.max_sim_steps);
    let iterations = match a.iterations {
        Some(n) => n,
        // Budget-bound: the iteration limit is only a cap.
        None if max_sim_steps > 0 => UNLIMITED_ITERATIONS,
        None => DEFAULT_ITERATIONS,
    };
    let mut es = (*a.es).clone();
    es.es.learning_rate = a.lr.unwrap_or(d.es.es.learning_rate);
    let mut o = TrainOptions {
        iterations,
        seed: a.seed,
        cma: a.cma.unwrap_or(d.cma),
        sigma0: a.sigma0.unwrap_or(d.sigma0),
        es,
        episodes: a.episodes.unwrap_or(d.episodes),
        crn: !a.no_crn,
        pair_episodes: !a.no_pair_episodes,
        reevaluate: a.reevaluate,
        max_sim_steps,
        hidden: a.hidden.clone(),
        output_activation: match a.output_activation {
            None => d.output_activation,
            Some(OutputArg::Linear) => crate::policy::Activation::Linear,
            Some(OutputArg::Tanh) => crate::policy::Activation::Tanh,
        },
        validate_every: a.validate_every,
        validate_episodes: a.validate_episodes,
        finalists: a.finalists,
        final_episodes: a.final_episodes,
        target_success: a.target_success,
        restarts: a.restarts,
        randomize: a.randomize.clone(),
        init: a.init.as_ref().map(|p| p.display().to_string()),
        keep_checkpoints: a.keep_checkpoints,
        ..d
    };
    // A population that scales with the network (SNES's) is the one of the
    // network these flags train, not the paper's.
    let io = crate::driver::policy_io(&a.setting.training_config()?);
    let n = crate::policy::Mlp::count_params(&o.sizes(io));
    o.popsize = match (a.popsize, paper) {
        (Some(p), _) => p,
        (None, true) => d.popsize,
        (None, false) => algo.defaults(n).map_or(d.popsize, |x| x.popsize),
    };
    Ok(o)
}

/// `forage train --algo ppo`'s options from its flags, refusing the evolution
/// strategies' own.
pub fn ppo_options(a: &TrainArgs) -> anyhow::Result<PpoTrainOptions> {
    if a.target_success.is_some() || a.restarts > 0 {
        anyhow::bail!("--target-success and --restarts are for the evolution strategies, not PPO");
    }
    if a.sessions.is_some_and(|n| n != 1) {
        anyhow::bail!("--sessions is for the evolution strategies: PPO trains one session");
    }
    if a.popsize.is_some() || a.sigma0.is_some() || a.episodes.is_some() || a.preset.is_some() {
        anyhow::bail!("--popsize, --sigma0, --episodes and --preset are for the evolution strategies, not PPO");
    }
    if a.randomize.is_some() {
        anyhow::bail!("--randomize is CMA-ES only: PPO trains on the one setting of --config");
    }
    if a.output_activation.is_some_and(|o| o != OutputArg::Linear) {
        anyhow::bail!("--output-activation is the evolution strategies': PPO's policy is a Gaussian around a linear output");
    }
    if a.cma.is_some() {
        anyhow::bail!("--cma is CMA-ES's covariance, not PPO's");
    }
    let p = &a.ppo;
    let d = PpoTrainOptions::default();
    let max_sim_steps = a.max_sim_steps.unwrap_or(0);
    let iterations = match a.iterations {
        Some(n) => n,
        // Budget-bound: the update limit is only a cap.
        None if max_sim_steps > 0 => UNLIMITED_ITERATIONS,
        None => DEFAULT_ITERATIONS,
    };
    Ok(PpoTrainOptions {
        iterations,
        max_sim_steps,
        validate_every: a.validate_every,
        validate_episodes: a.validate_episodes,
        ppo: crate::learn::PpoConfig {
            seed: a.seed,
            episodes_per_update: p.batch,
            num_envs: p.batch,
            update_epochs: p.epochs,
            num_minibatches: p.minibatches,
            learning_rate: a.lr.unwrap_or(d.ppo.learning_rate),
            ent_coef: p.ent_coef,
            init_log_std: p.init_log_std,
            reward_scale: p.reward_scale,
            hidden: a.hidden.clone(),
            ..d.ppo
        },
    })
}

/// `forage train --algo ppo`: the same run folder and progress bar as CMA-ES.
fn run_ppo(a: TrainArgs) -> anyhow::Result<()> {
    use crate::train::train_ppo;
    let opts = ppo_options(&a)?;
    with_team(|team| {
        if team.size() > 1 {
            anyhow::bail!("--algo ppo trains on one process: run it without mpirun");
        }
        Ok(())
    })?;
    let cfg = a.setting.training_config()?;
    let mut meter = TrainMeter::new(opts.iterations, opts.max_sim_steps);
    let pb = RunProgress::new(meter.len(1), "train ppo", a.progress_every);
    let t0 = std::time::Instant::now();
    let log = with_threads(a.threads, || {
        train_ppo(
            &cfg,
            &opts,
            &a.out,
            a.resume,
            &mut one_session_bar(&pb, &mut meter),
        )
    })??;
    pb.finish();
    println!("run folder      {}", a.out.display());
    println!("updates         {}", log.len());
    println!(
        "macro steps     {}",
        log.iter().map(|r| r.sim_steps).sum::<u64>()
    );
    if let Some(r) = log.last() {
        println!(
            "last update     mean reward {:.1}, max {:.1}, success {:.0} %",
            r.mean_reward,
            r.max_reward,
            100.0 * r.success_rate
        );
    }
    println!("this session    {:.1} s wall", t0.elapsed().as_secs_f64());
    println!(
        "evaluate with   forage eval --policy {}",
        a.out.join("best.json").display()
    );
    Ok(())
}

/// The progress bar's (and progress line's) text for one iteration.
/// The observer of a one-session run: the charts, and every iteration on `pb`.
fn one_session_bar<'a>(
    pb: &'a RunProgress,
    meter: &'a mut TrainMeter,
) -> Charts<impl FnMut(usize, &crate::train::LogRow, usize) + 'a> {
    Charts(move |_, row: &crate::train::LogRow, it| {
        pb.set(
            meter.position(1, row, it),
            progress_text(row.mean_reward, row.max_reward, row.success_rate),
        );
    })
}

fn progress_text(mean_reward: f64, max_reward: f64, success_rate: f64) -> String {
    format!(
        "reward mean {mean_reward:.0} max {max_reward:.0} success {:.0} %",
        100.0 * success_rate
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[derive(Parser)]
    struct Cli {
        #[command(flatten)]
        train: TrainArgs,
    }

    fn options(args: &[&str]) -> anyhow::Result<TrainOptions> {
        let a = Cli::try_parse_from(std::iter::once("train").chain(args.iter().copied()))?;
        es_options(&a.train)
    }

    #[test]
    fn the_default_is_the_studied_one_and_the_preset_the_papers() {
        let d = options(&[]).unwrap();
        assert_eq!(d, TrainOptions::default());
        assert_eq!((d.cma, d.popsize, d.episodes), (Covariance::Sep, 8, 3));
        assert_eq!(d.output_activation, crate::policy::Activation::Tanh);
        assert_eq!(d.max_sim_steps, crate::train::DEFAULT_BUDGET);
        assert_eq!(d.iterations, UNLIMITED_ITERATIONS);
        let p = options(&["--algo", "cmaes", "--preset", "paper"]).unwrap();
        assert_eq!(p, TrainOptions::paper());
        assert_eq!((p.cma, p.popsize), (Covariance::Full, 8));
        assert_eq!(p.output_activation, crate::policy::Activation::Linear);
        assert_eq!((p.iterations, p.max_sim_steps), (DEFAULT_ITERATIONS, 0));
        // An explicit limit wins; a budget alone leaves the iterations unlimited.
        assert_eq!(options(&["--iterations", "7"]).unwrap().iterations, 7);
        let b = options(&[
            "--algo",
            "cmaes",
            "--preset",
            "paper",
            "--max-sim-steps",
            "5",
        ]);
        assert_eq!(b.unwrap().iterations, UNLIMITED_ITERATIONS);
        // Full CMA-ES by name; the covariance is refused for the others.
        assert_eq!(options(&["--algo", "cmaes"]).unwrap().cma, Covariance::Full);
        assert!(options(&["--algo", "es", "--cma", "sep"]).is_err());
        assert!(options(&[
            "--algo",
            "cmaes",
            "--preset",
            "paper",
            "--output-activation",
            "tanh"
        ])
        .is_err());
        let es = options(&["--algo", "es"]).unwrap();
        assert_eq!((es.popsize, es.cma), (200, Covariance::Full));
        // SNES: the textbook population of the network trained.
        let snes = options(&["--algo", "snes"]).unwrap();
        assert_eq!((snes.popsize, snes.episodes, snes.sigma0), (29, 3, 0.1));
        assert_eq!(snes.label(), "snes");
        // 6-8-3: 83 parameters, 4 + ⌊3 ln 83⌋ = 17.
        assert_eq!(
            options(&["--algo", "snes", "--hidden", "8"])
                .unwrap()
                .popsize,
            17
        );
        // Every ask/tell entry of the registry is a --algo value.
        for algo in crate::learn::registry::ask_tell() {
            assert_eq!(options(&["--algo", algo.name]).unwrap().label(), algo.label);
        }
    }

    #[test]
    fn the_meter_counts_steps_only_when_the_budget_alone_stops_the_run() {
        let row = |steps| crate::train::LogRow {
            iteration: 0,
            mean_reward: 0.0,
            max_reward: 0.0,
            success_rate: 0.0,
            sim_steps: steps,
            wall_seconds: 0.0,
            val_success: f64::NAN,
            val_return: f64::NAN,
        };
        let mut m = TrainMeter::new(UNLIMITED_ITERATIONS, 1000);
        assert_eq!(m.len(2), 2000);
        assert_eq!(m.position(1, &row(600), 1), 600);
        assert_eq!(m.position(1, &row(600), 2), 1000);
        assert_eq!(m.position(2, &row(100), 1), 1100);
        let mut m = TrainMeter::new(10, 1000);
        assert_eq!(m.len(3), 30);
        assert_eq!(m.position(2, &row(600), 4), 14);
    }
}
