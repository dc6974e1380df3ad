//! Training with an evolution strategy: CMA-ES (the paper's method, full or
//! sep), OpenAI-ES or PGPE, all through `forage_learn`'s ask/tell interface:
//! the iteration loop, variance control, validation, the archive of
//! finalists, checkpoints and resume.
//!
//! By default every candidate of an iteration is scored on the same episodes
//! (common random numbers); without them, each candidate (or each mirrored
//! pair) gets episodes of its own. Seeds come from (run seed, iteration,
//! episode index) only, so the result does not depend on the number of
//! threads, and a resumed run continues exactly where the killed one stopped.
use std::path::Path;
use std::time::Instant;

use anyhow::{bail, Context};
use serde::{Deserialize, Serialize};

use super::randomize::{EnvSource, Randomize};
use super::run::{
    check_resumable, mean_or, wall_seconds, write_atomic, write_csv, write_log, LogRow, RunDir,
    GIT_COMMIT,
};
use super::score::{better_validation, score_each_on, score_on, success_and_return};
use super::team::{agree, hash_f64s, Solo, Team};
use crate::config::Config;
use crate::episode::{episode_seed, SeedDomain};
use crate::learn::cmaes::{CmaEs, CmaMode, CmaOptions};
use crate::learn::{AskTell, OpenAiEs, OpenAiEsOptions, Pgpe, PgpeOptions};
use crate::policy::{Activation, Mlp, PolicyFile};
use crate::render::charts::{training_curve, Marker};
use crate::task::foraging::{ACT_DIM, OBS_DIM};
use crate::task::EpisodeStats;

/// The paper's network: 6 → 64 tanh → 64 tanh → 3 linear.
pub const PAPER_SIZES: [usize; 4] = [OBS_DIM, 64, 64, ACT_DIM];

/// Generations of a `--preset paper` session (the paper gives no number; a
/// seed-1 run continued to 1,200 found no better policy, docs/RESULTS.md).
pub const DEFAULT_ITERATIONS: usize = 600;

/// The default training budget in simulated macro steps: the 10-seed study
/// of docs/TRAINING.md chose it (sep-CMA-ES λ = 8 with a tanh output reaches
/// ≥ 80 % held out on 9 of 10 seeds, about 5 minutes a run on 2 cores).
pub const DEFAULT_BUDGET: u64 = 12_000_000;

/// The iteration limit of a run bounded by its budget instead: high enough
/// never to be reached before [`DEFAULT_BUDGET`] (≈ 800 generations).
pub const UNLIMITED_ITERATIONS: usize = 100_000_000;

/// Whether a run with this iteration limit stops at its step budget only.
pub fn budget_only(iterations: usize) -> bool {
    iterations >= UNLIMITED_ITERATIONS
}

/// CMA-ES's covariance model (stored as `full` / `sep` in `train.json`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Covariance {
    /// The full covariance matrix (the paper's CMA-ES).
    Full,
    /// Diagonal only (sep-CMA-ES): linear time and memory in the parameters.
    Sep,
}

impl Covariance {
    /// The optimiser's mode.
    pub fn mode(self) -> CmaMode {
        match self {
            Covariance::Full => CmaMode::Full,
            Covariance::Sep => CmaMode::Sep,
        }
    }
}

/// The evolution strategy (stored as `cmaes` / `es` / `pgpe` in `train.json`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Strategy {
    /// CMA-ES (full or sep, see [`TrainOptions::cma`]), the paper's method.
    #[default]
    Cmaes,
    /// OpenAI-ES (Salimans et al. 2017).
    Es,
    /// PGPE with ClipUp (Toklu et al. 2020).
    Pgpe,
}

impl Strategy {
    /// The name policies and curves carry.
    pub fn label(self, cma: Covariance) -> &'static str {
        match (self, cma) {
            (Strategy::Cmaes, Covariance::Full) => "cma-es",
            (Strategy::Cmaes, Covariance::Sep) => "sep-cma-es",
            (Strategy::Es, _) => "openai-es",
            (Strategy::Pgpe, _) => "pgpe",
        }
    }
}

/// The hyper-parameters of OpenAI-ES and PGPE beyond population and σ₀
/// (defaults: `forage_learn`'s, the papers').
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EsParams {
    /// OpenAI-ES: Adam's learning rate.
    pub learning_rate: f64,
    /// OpenAI-ES: L2 weight decay.
    pub weight_decay: f64,
    /// PGPE: ClipUp's maximum speed (norm of one step of the mean).
    pub max_speed: f64,
    /// PGPE: ClipUp's step size (`None` = max_speed / 2).
    pub center_lr: Option<f64>,
    /// PGPE: ClipUp's momentum.
    pub momentum: f64,
    /// PGPE: learning rate of the standard deviations.
    pub stdev_lr: f64,
    /// PGPE: largest relative change of a standard deviation per generation.
    pub stdev_max_change: f64,
}

impl Default for EsParams {
    fn default() -> Self {
        let (e, p) = (OpenAiEsOptions::default(), PgpeOptions::default());
        EsParams {
            learning_rate: e.learning_rate,
            weight_decay: e.weight_decay,
            max_speed: p.max_speed,
            center_lr: p.center_lr,
            momentum: p.momentum,
            stdev_lr: p.stdev_lr,
            stdev_max_change: p.stdev_max_change,
        }
    }
}

/// Training options (stored in the run folder as `train.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainOptions {
    /// Iterations (generations) to run in total.
    pub iterations: usize,
    /// Run seed: network initialisation, the strategy's sampling, episode seeds.
    pub seed: u64,
    /// The evolution strategy.
    #[serde(default)]
    pub algo: Strategy,
    /// CMA-ES's covariance: `full` (the paper's) or `sep` (diagonal).
    pub cma: Covariance,
    /// Population size λ (the paper: 8; OpenAI-ES and PGPE: even).
    pub popsize: usize,
    /// Initial step size: CMA-ES's σ₀ (the paper: 0.1), OpenAI-ES's fixed σ,
    /// PGPE's initial standard deviation of every parameter.
    pub sigma0: f64,
    /// OpenAI-ES and PGPE hyper-parameters.
    #[serde(default)]
    pub es: EsParams,
    /// Episodes per candidate (the paper: 3).
    pub episodes: usize,
    /// Common random numbers: every candidate of an iteration plays the same
    /// `episodes` episodes (the paper's choice), so the ranking compares
    /// policies, not episodes. Off: each candidate (or mirrored pair, see
    /// `pair_episodes`) draws episodes of its own.
    #[serde(default = "yes")]
    pub crn: bool,
    /// Without `crn`: the two candidates m ± δ of a mirrored pair (OpenAI-ES,
    /// PGPE) still share their episodes, so their difference measures δ.
    #[serde(default = "yes")]
    pub pair_episodes: bool,
    /// Re-evaluate the incumbent: every validation plays fresh episodes, and
    /// the best validated policy so far is scored again on them, its score
    /// being the pooled mean over all its validation episodes, so a lucky
    /// validation is corrected instead of kept (off: every validation plays
    /// the same `validate_episodes` episodes, as before issue #17).
    #[serde(default)]
    pub reevaluate: bool,
    /// Also stop once training has simulated this many macro steps (0 = no
    /// limit): equal budgets across strategies.
    #[serde(default)]
    pub max_sim_steps: u64,
    /// Hidden layer widths (the paper: 64, 64).
    pub hidden: Vec<usize>,
    /// The output layer's activation: linear (the paper's network; the
    /// environment clips to ±1) or tanh (squashed into ±1).
    #[serde(default = "linear")]
    pub output_activation: Activation,
    /// Every this many iterations, the distribution mean and the iteration's best
    /// candidate are scored on `validate_episodes` held-out episodes, and
    /// `best.json` is the best validated policy (0 = never; then `best.json` is
    /// the best 3-episode candidate, which selection on noise flatters). A run
    /// that reaches its last iteration without any validation (fewer iterations
    /// than this) validates once there, so it still ships a validated policy.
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
    /// Keep the optimiser state (`checkpoint-*.cma`, `eigenbasis-*.cma`) when the
    /// run finishes, so that `--resume` with more `--iterations` can extend it.
    /// Off by default: at the paper's network that is ~280 MB per run folder,
    /// and a finished run needs none of it (resuming it is a no-op without it).
    /// A choice of this invocation, not of the run: not stored in `train.json`.
    #[serde(skip)]
    pub keep_checkpoints: bool,
}

fn yes() -> bool {
    true
}

/// A train.json from before `output_activation` trained the paper's network.
fn linear() -> Activation {
    Activation::Linear
}

fn default_finalists() -> usize {
    5
}

fn default_final_episodes() -> usize {
    100
}

/// The default of `forage train`, chosen by the study of docs/TRAINING.md:
/// sep-CMA-ES, λ = 8, σ₀ = 0.1, 3 episodes a candidate, the paper's network
/// with a tanh output layer, [`DEFAULT_BUDGET`] macro steps, one session.
/// [`TrainOptions::paper`] is the paper's CMA-ES.
impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            iterations: UNLIMITED_ITERATIONS,
            seed: 1,
            algo: Strategy::Cmaes,
            cma: Covariance::Sep,
            popsize: 8,
            sigma0: 0.1,
            es: EsParams::default(),
            episodes: 3,
            crn: true,
            pair_episodes: true,
            reevaluate: false,
            max_sim_steps: DEFAULT_BUDGET,
            hidden: vec![64, 64],
            output_activation: Activation::Tanh,
            validate_every: 10,
            validate_episodes: 24,
            finalists: default_finalists(),
            final_episodes: default_final_episodes(),
            randomize: None,
            init: None,
            keep_checkpoints: false,
        }
    }
}

impl TrainOptions {
    /// The paper's CMA-ES (`--preset paper`, Figure 6): full covariance,
    /// λ = 8, σ₀ = 0.1, 3 episodes a candidate, the paper's linear output
    /// layer, [`DEFAULT_ITERATIONS`] generations and no step budget (the
    /// default of `forage train` before issue #17, run as 5 sessions).
    pub fn paper() -> TrainOptions {
        TrainOptions {
            iterations: DEFAULT_ITERATIONS,
            cma: Covariance::Full,
            max_sim_steps: 0,
            output_activation: Activation::Linear,
            ..TrainOptions::default()
        }
    }

    /// The defaults of a strategy: CMA-ES's are [`TrainOptions::default`]
    /// (sep-CMA-ES, λ = 8); OpenAI-ES's and PGPE's a population of 200
    /// mirrored candidates at σ = 0.02, each on 1 episode (common to the
    /// generation), at the same budget and output layer.
    pub fn defaults(algo: Strategy) -> TrainOptions {
        let d = TrainOptions::default();
        match algo {
            Strategy::Cmaes => d,
            Strategy::Es | Strategy::Pgpe => TrainOptions {
                algo,
                // The covariance is CMA-ES's; the others store the neutral value.
                cma: Covariance::Full,
                popsize: 200,
                sigma0: OpenAiEsOptions::default().sigma,
                episodes: 1,
                ..d
            },
        }
    }

    /// CMA-ES's textbook population for this network: 4 + ⌊3 ln n⌋ (29 at
    /// the paper's n = 4,803; the default is 8, docs/TRAINING.md says why).
    pub fn textbook_cma_popsize(&self) -> usize {
        let n = Mlp::count_params(&self.sizes()) as f64;
        4 + (3.0 * n.ln()).floor() as usize
    }

    /// The network a run trains, its parameters not yet set: tanh hidden
    /// layers, the output layer's activation from `output_activation`.
    pub fn network(&self) -> Mlp {
        let sizes = self.sizes();
        let mut acts = vec![Activation::Tanh; sizes.len() - 1];
        acts[sizes.len() - 2] = self.output_activation;
        Mlp::with_activations(&sizes, &acts).expect("layer widths are checked when parsed")
    }

    /// Layer sizes of the network.
    pub fn sizes(&self) -> Vec<usize> {
        let mut s = vec![OBS_DIM];
        s.extend(&self.hidden);
        s.push(ACT_DIM);
        s
    }
}

/// The optimiser of a run, whichever strategy it is.
enum Search {
    Cma(Box<CmaEs>),
    Es(OpenAiEs),
    Pgpe(Pgpe),
}

impl Search {
    /// A fresh search from `x0` with the run's options.
    fn new(opts: &TrainOptions, x0: Vec<f64>) -> anyhow::Result<Search> {
        let e = &opts.es;
        Ok(match opts.algo {
            Strategy::Cmaes => Search::Cma(Box::new(CmaEs::new(
                x0,
                opts.sigma0,
                CmaOptions {
                    popsize: Some(opts.popsize),
                    mode: opts.cma.mode(),
                    seed: opts.seed,
                },
            )?)),
            Strategy::Es => Search::Es(OpenAiEs::new(
                x0,
                OpenAiEsOptions {
                    popsize: opts.popsize,
                    sigma: opts.sigma0,
                    learning_rate: e.learning_rate,
                    weight_decay: e.weight_decay,
                    seed: opts.seed,
                },
            )?),
            Strategy::Pgpe => Search::Pgpe(Pgpe::new(
                x0,
                PgpeOptions {
                    popsize: opts.popsize,
                    stdev_init: opts.sigma0,
                    max_speed: e.max_speed,
                    center_lr: e.center_lr,
                    momentum: e.momentum,
                    stdev_lr: e.stdev_lr,
                    stdev_max_change: e.stdev_max_change,
                    seed: opts.seed,
                },
            )?),
        })
    }

    /// The state saved in the run folder as `file` (errors name the file).
    fn load(algo: Strategy, path: &Path) -> anyhow::Result<Search> {
        Ok(match algo {
            Strategy::Cmaes => Search::Cma(Box::new(CmaEs::load(path)?)),
            Strategy::Es => Search::Es(OpenAiEs::load(path)?),
            Strategy::Pgpe => Search::Pgpe(Pgpe::load(path)?),
        })
    }

    /// Save the state after iteration `it` under a new name in `run`; returns
    /// that name. CMA-ES keeps its eigenbasis in a file of its own, rewritten
    /// only when it changes (every 121 generations at n = 4,803): 92 MB a
    /// generation, not 369.
    fn save(&self, run: &RunDir, it: usize) -> anyhow::Result<String> {
        Ok(match self {
            Search::Cma(es) => {
                let file = format!("checkpoint-{it:05}.cma");
                let basis = format!("eigenbasis-{:05}.cma", es.eigen_count());
                es.save_with_basis(run.path(&file), Some(run.path(&basis)))?;
                file
            }
            Search::Es(es) => {
                let file = format!("checkpoint-{it:05}.json");
                es.save(run.path(&file))?;
                file
            }
            Search::Pgpe(es) => {
                let file = format!("checkpoint-{it:05}.json");
                es.save(run.path(&file))?;
                file
            }
        })
    }

    /// After the checkpoint naming it is in place: delete CMA-ES eigenbasis
    /// files other than the current one.
    fn remove_stale(&self, run: &RunDir) {
        if let Search::Cma(es) = self {
            remove_stale_bases(&run.dir, &format!("eigenbasis-{:05}.cma", es.eigen_count()));
        }
    }

    fn ask(&mut self) -> Vec<Vec<f64>> {
        match self {
            Search::Cma(s) => AskTell::ask(s.as_mut()),
            Search::Es(s) => s.ask(),
            Search::Pgpe(s) => s.ask(),
        }
    }

    fn tell(&mut self, fitness: &[f64]) -> anyhow::Result<()> {
        match self {
            Search::Cma(s) => AskTell::tell(s.as_mut(), fitness)?,
            Search::Es(s) => s.tell(fitness)?,
            Search::Pgpe(s) => s.tell(fitness)?,
        }
        Ok(())
    }

    fn mean(&self) -> &[f64] {
        match self {
            Search::Cma(s) => AskTell::mean(s.as_ref()),
            Search::Es(s) => s.mean(),
            Search::Pgpe(s) => s.mean(),
        }
    }

    fn mirrored(&self) -> bool {
        !matches!(self, Search::Cma(_))
    }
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

/// Read a `null` back as −∞ (a best score before any score).
fn null_as_neg_inf<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NEG_INFINITY))
}

/// What the checkpoint holds besides the optimiser state.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Progress {
    iterations_done: usize,
    /// The optimiser state file (in the run folder) matching `iterations_done`
    /// (`checkpoint-K.cma` for CMA-ES, `checkpoint-K.json` for the others).
    cma_file: String,
    #[serde(deserialize_with = "null_as_neg_inf")]
    best_fitness: f64,
    best_params: Vec<f64>,
    best_iteration: usize,
    /// (success rate, mean return) of `best_params` on the validation episodes.
    best_validation: Option<(f64, f64)>,
    /// Validation episodes behind `best_validation` (pooled under
    /// `TrainOptions::reevaluate`).
    #[serde(default)]
    best_episodes: usize,
    /// The best validated policies so far, best first (see `TrainOptions::finalists`).
    #[serde(default)]
    finalists: Vec<Finalist>,
    /// The finalist that won the re-validation, once the run has finished.
    #[serde(default)]
    final_pick: Option<FinalScore>,
    /// The run finished and its optimiser state files were deleted
    /// (`TrainOptions::keep_checkpoints` off): it can no longer be extended.
    #[serde(default)]
    checkpoints_removed: bool,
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

impl Progress {
    /// A run before its first iteration, starting from `params`.
    fn fresh(params: Vec<f64>) -> Progress {
        Progress {
            iterations_done: 0,
            cma_file: String::new(),
            best_fitness: f64::NEG_INFINITY,
            best_params: params,
            best_iteration: 0,
            best_validation: None,
            best_episodes: 0,
            finalists: Vec::new(),
            final_pick: None,
            checkpoints_removed: false,
            log: Vec::new(),
        }
    }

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

    /// Replace the finalist holding `params` (if any) by its new validation.
    fn rescore_finalist(&mut self, k: usize, params: &[f64], v: (f64, f64)) {
        if let Some(i) = self.finalists.iter().position(|f| f.params == params) {
            let f = self.finalists.remove(i);
            self.offer_finalist(k, f.iteration, params, v);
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

/// Mean of some values (0 when there are none).
fn mean(v: impl Iterator<Item = f64>) -> f64 {
    mean_or(v, 0.0)
}

/// Write a policy file for `params` with the run's metadata.
pub fn policy_file(
    net: &Mlp,
    params: &[f64],
    cfg: &Config,
    opts: &TrainOptions,
    iteration: usize,
    fitness: f64,
) -> PolicyFile {
    let mut mlp = net.clone();
    mlp.set_flat(params);
    let meta = serde_json::json!({
        "algorithm": opts.algo.label(opts.cma),
        "cma": opts.cma,
        "seed": opts.seed,
        "iteration": iteration,
        "fitness_mean_return": fitness,
        "git_commit": GIT_COMMIT,
        "train_options": opts,
        "config": cfg,
    });
    PolicyFile::new(&mlp, None, meta)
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
    train_on(&Solo, cfg, opts, out, resume, on_iter)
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
    on_iter: OnIteration,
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
    if opts.algo != Strategy::Cmaes && opts.cma != Covariance::Full {
        bail!(
            "the covariance (--cma) is CMA-ES's: it does not apply to {}",
            opts.algo.label(opts.cma)
        );
    }
    let net = opts.network();
    let sizes = opts.sizes();
    let prog_path = run.path("checkpoint.json");
    let (mut es, mut prog) = if resume && prog_path.exists() {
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
            if prog.iterations_done >= opts.iterations {
                // Finished: every file of the run is in place; nothing to do.
                return Ok(prog.log);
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
        let es = Search::load(opts.algo, &run.path(&prog.cma_file))?;
        (es, prog)
    } else {
        agree(team, 0, "the iterations done")?;
        if resume && root {
            tracing::warn!(
                "note: no checkpoint in {}, starting a new run",
                out.display()
            );
        }
        if root {
            write_atomic(&run.path("config.toml"), cfg.to_toml().as_bytes())?;
            write_atomic(
                &run.path("train.json"),
                serde_json::to_string_pretty(opts)?.as_bytes(),
            )?;
        }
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
        let es = Search::new(opts, mlp.flat().to_vec())?;
        (es, Progress::fresh(mlp.flat().to_vec()))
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
    while prog.iterations_done < opts.iterations
        && (opts.max_sim_steps == 0 || steps_done(&prog.log) < opts.max_sim_steps)
    {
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
        es.tell(&fitness)?;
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
            let group = if opts.reevaluate {
                reevaluation_group(it)
            } else {
                0
            };
            let vseeds: Vec<u64> = (0..opts.validate_episodes as u64)
                .map(|e| episode_seed(SeedDomain::Validation, opts.seed, group, e))
                .collect();
            let mut pair = vec![es.mean().to_vec(), cands[bi].clone()];
            let incumbent = opts.reevaluate && prog.best_validation.is_some();
            if incumbent {
                pair.push(prog.best_params.clone());
            }
            let vstats = score_on(team, &envs, &net, &pair, &vseeds)?;
            if incumbent {
                // Pool the incumbent's new episodes with its earlier ones.
                let (old, n_old) = (prog.best_validation.expect("incumbent"), prog.best_episodes);
                let new = success_and_return(&vstats[2]);
                let n_new = vseeds.len();
                let w =
                    |a: f64, b: f64| (a * n_old as f64 + b * n_new as f64) / (n_old + n_new) as f64;
                let pooled = (w(old.0, new.0), w(old.1, new.1));
                prog.best_validation = Some(pooled);
                prog.best_episodes = n_old + n_new;
                prog.best_fitness = pooled.1;
                let best = prog.best_params.clone();
                prog.rescore_finalist(opts.finalists, &best, pooled);
            }
            for (params, st) in pair.iter().zip(&vstats).take(2) {
                let v = success_and_return(st);
                prog.offer_finalist(opts.finalists, it, params, v);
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
                    if root {
                        policy_file(&net, params, cfg, opts, it, v.1)
                            .save(run.path("best.json"))?;
                    }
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
            wall_seconds: wall_seconds(t0),
            val_success,
            val_return,
        };
        prog.log.push(row.clone());
        prog.iterations_done = it;
        prog.final_pick = None;
        if root {
            // Optimiser state under a new name first, then the progress that names
            // it, then drop the old state: a kill at any point leaves a consistent pair.
            let old = std::mem::replace(&mut prog.cma_file, es.save(&run, it)?);
            write_atomic(&prog_path, serde_json::to_string(&prog)?.as_bytes())?;
            if !old.is_empty() {
                let _ = std::fs::remove_file(run.path(&old));
            }
            es.remove_stale(&run);
            policy_file(&net, es.mean(), cfg, opts, it, f64::NAN).save(run.path("mean.json"))?;
            write_log(&run, &prog.log)?;
            if it % 10 == 0 {
                draw_curve(&run, &prog.log, prog.best_marker(), opts)?;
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
        on_iter(&row, it);
    }
    if prog.final_pick.is_none() && opts.final_episodes > 0 && !prog.finalists.is_empty() {
        revalidate_finalists(team, &run, &envs, &net, cfg, opts, &mut prog)?;
        if root {
            write_atomic(&prog_path, serde_json::to_string(&prog)?.as_bytes())?;
        }
    }
    if !root {
        return Ok(prog.log);
    }
    draw_curve(&run, &prog.log, prog.best_marker(), opts)?;
    if !opts.keep_checkpoints {
        // The record first, then the files: a kill in between leaves files that
        // nothing names (harmless), never a record naming missing files.
        prog.checkpoints_removed = true;
        write_atomic(&prog_path, serde_json::to_string(&prog)?.as_bytes())?;
        remove_optimiser_files(&run.dir);
    }
    Ok(prog.log)
}

/// Delete every optimiser state file (`checkpoint-*.cma`, `eigenbasis-*.cma`,
/// `checkpoint-*.json`) of a finished run folder.
fn remove_optimiser_files(dir: &Path) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let cma = name.starts_with("checkpoint-") || name.starts_with("eigenbasis-");
        let es = name.starts_with("checkpoint-") && name.ends_with(".json");
        if cma && name.ends_with(".cma") || es {
            let _ = std::fs::remove_file(e.path());
        }
    }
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

/// The options a run folder was started with (its `train.json`).
pub fn read_options(out: &Path) -> anyhow::Result<TrainOptions> {
    let path = out.join("train.json");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("{}: cannot read train.json", out.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}", path.display()))
}

/// The progress record of a run folder (its `checkpoint.json`).
fn read_progress(out: &Path) -> anyhow::Result<Progress> {
    let path = out.join("checkpoint.json");
    serde_json::from_str(
        &std::fs::read_to_string(&path)
            .with_context(|| format!("cannot read {}", path.display()))?,
    )
    .with_context(|| format!("{}: corrupt checkpoint", path.display()))
}

/// The finalist re-validation result of a finished run folder, if it has one.
pub fn final_pick(out: &Path) -> anyhow::Result<Option<FinalScore>> {
    Ok(read_progress(out)?.final_pick)
}

/// Whether the run in `out`, trained with `opts`, has finished: every
/// iteration done (or the step budget spent) and, if it had finalists to
/// re-validate, their re-validation done. False before its first checkpoint.
pub fn finished(out: &Path, opts: &TrainOptions) -> anyhow::Result<bool> {
    if !out.join("checkpoint.json").exists() {
        return Ok(false);
    }
    let p = read_progress(out)?;
    let steps: u64 = p.log.iter().map(|r| r.sim_steps).sum();
    let done = p.iterations_done >= opts.iterations
        || (opts.max_sim_steps > 0 && steps >= opts.max_sim_steps);
    let revalidated = p.final_pick.is_some() || opts.final_episodes == 0 || p.finalists.is_empty();
    Ok(done && revalidated)
}

/// One row of `finalists.csv`.
#[derive(Serialize)]
struct FinalistRow {
    rank: usize,
    iteration: usize,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    validation_success: f64,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    final_success: f64,
    #[serde(serialize_with = "forage_env::csv_fields::display")]
    final_mean_return: f64,
    chosen: bool,
}

/// Re-score the finalists on `final_episodes` validation episodes they were
/// never selected on, write the winner to `best.json` and every score to
/// `finalists.csv`.
fn revalidate_finalists(
    team: &dyn Team,
    run: &RunDir,
    envs: &EnvSource,
    net: &Mlp,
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
    let stats = score_on(team, envs, net, &params, &seeds)?;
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
    let rows: Vec<FinalistRow> = scores
        .iter()
        .enumerate()
        .map(|(i, s)| FinalistRow {
            rank: i + 1,
            iteration: s.iteration,
            validation_success: s.validation_success,
            final_success: s.success,
            final_mean_return: s.mean_return,
            chosen: i == win,
        })
        .collect();
    if team.is_root() {
        write_csv(&run.path("finalists.csv"), &rows)?;
    }
    let w = scores[win].clone();
    let mut file = policy_file(
        net,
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
    if team.is_root() {
        file.save(run.path("best.json"))?;
    }
    prog.best_params = prog.finalists[win].params.clone();
    prog.best_iteration = w.iteration;
    prog.best_fitness = w.mean_return;
    prog.final_pick = Some(w);
    Ok(())
}

/// `curve.png` (the paper's Figure 6): mean and max reward per iteration, with
/// the iteration `best.json` comes from marked.
fn draw_curve(
    run: &RunDir,
    log: &[LogRow],
    best: Option<(usize, String)>,
    opts: &TrainOptions,
) -> anyhow::Result<()> {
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
        &format!("{}: reward per iteration", opts.algo.label(opts.cma)),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn empty() -> Progress {
        Progress::fresh(Vec::new())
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
