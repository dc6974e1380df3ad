//! What a run of an evolution strategy is told: [`TrainOptions`] (stored in
//! the run folder as `train.json`), its defaults and the network it trains.
//! The strategies themselves and their hyper-parameters' defaults are
//! `forage_learn`'s ([`crate::learn::registry`]); this file only says which
//! one a run uses and how it is scored.
use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::learn::cmaes::CmaMode;
use crate::learn::registry::{self, Algorithm, Params};
use crate::policy::{Activation, Mlp, PolicyFile};
use crate::task::foraging::{ACT_DIM, OBS_DIM};

use super::randomize::Randomize;
use super::run::GIT_COMMIT;

/// The paper's network: 6 → 64 tanh → 64 tanh → 3 linear.
pub const PAPER_SIZES: [usize; 4] = [OBS_DIM, 64, 64, ACT_DIM];

/// Generations of a `--preset paper` session (the paper gives no number; a
/// seed-1 run continued to 1,200 found no better policy, docs/RESULTS.md).
pub const DEFAULT_ITERATIONS: usize = 600;

/// The default training budget in simulated macro steps: the 10-seed study
/// of docs/TRAINING.md chose it (sep-CMA-ES λ = 8 with a tanh output reaches
/// ≥ 80 % held out on 9 of 10 seeds, about 5 minutes a run on 2 cores).
pub const DEFAULT_BUDGET: u64 = 12_000_000;

pub use super::run::{budget_only, UNLIMITED_ITERATIONS};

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

/// The strategy's name in `train.json` (`cmaes`, `es`, `pgpe`, `snes`): the
/// `stored` name of an ask/tell entry of [`registry::ALGORITHMS`] (CMA-ES's
/// two covariances share `cmaes` and differ by [`TrainOptions::cma`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Strategy(&'static str);

impl Strategy {
    /// The name of `algo`'s strategy.
    pub fn of(algo: &Algorithm) -> Strategy {
        Strategy(algo.stored)
    }

    /// Its `train.json` name.
    pub fn name(self) -> &'static str {
        self.0
    }
}

/// `cmaes`: a `train.json` from before other strategies existed.
impl Default for Strategy {
    fn default() -> Self {
        Strategy("cmaes")
    }
}

impl Serialize for Strategy {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.0)
    }
}

impl<'de> Deserialize<'de> for Strategy {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        registry::ask_tell()
            .find(|a| a.stored == name)
            .map(Strategy::of)
            .ok_or_else(|| {
                let known: Vec<&str> = registry::ask_tell().map(|a| a.stored).collect();
                serde::de::Error::custom(format!(
                    "unknown strategy `{name}`, expected one of {}",
                    known.join(", ")
                ))
            })
    }
}

/// The entry of `--algo name` (an ask/tell strategy or PPO); panics on a
/// name not in the registry (for tests and fixed names).
pub fn algorithm(name: &str) -> &'static Algorithm {
    registry::find(name).unwrap_or_else(|| panic!("no algorithm `{name}` in the registry"))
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
    /// The strategies' hyper-parameters (OpenAI-ES, PGPE, SNES; flat in
    /// `train.json`, each strategy reading its own).
    #[serde(default)]
    pub es: Params,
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
    /// Stop early once a validation's success rate reaches this (0–1), before
    /// the budget is spent; the finalists are then re-scored as at any end.
    /// `None`: spend the budget. Left out of `train.json` when unset, so the
    /// files of runs without it stay as they were.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_success: Option<f64>,
    /// Restart the search at most this many times when it collapses (its
    /// training success, averaged over 10 generations, falls below a quarter
    /// of its best such average, once that was at least 20 %): from the best
    /// validated policy, with σ₀ again and twice the population each time
    /// (IPOP-CMA-ES, Auger & Hansen 2005). 0 (the default) = never. Left out
    /// of `train.json` at 0.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub restarts: usize,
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

fn is_zero(v: &usize) -> bool {
    *v == 0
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
        let sep = algorithm("sepcma");
        let d = sep
            .defaults(Mlp::count_params(&PAPER_SIZES))
            .expect("sep-CMA-ES is an ask/tell strategy");
        TrainOptions {
            iterations: UNLIMITED_ITERATIONS,
            seed: 1,
            algo: Strategy::of(sep),
            cma: Covariance::Sep,
            popsize: d.popsize,
            sigma0: d.sigma,
            es: Params::default(),
            episodes: d.episodes,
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
            target_success: None,
            restarts: 0,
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

    /// The defaults of an ask/tell strategy: [`TrainOptions::default`]'s
    /// budget, network and validation with the registry's population, step
    /// size and episodes a candidate at the paper's network (sep-CMA-ES's
    /// are [`TrainOptions::default`] itself; OpenAI-ES's and PGPE's a
    /// population of 200 mirrored candidates at σ = 0.02 on 1 episode).
    pub fn defaults(algo: &Algorithm) -> TrainOptions {
        let d = algo
            .defaults(Mlp::count_params(&PAPER_SIZES))
            .unwrap_or_else(|| panic!("{}: not an evolution strategy", algo.name));
        TrainOptions {
            algo: Strategy::of(algo),
            // The covariance is CMA-ES's; the others store the neutral value.
            cma: match algo.cma {
                Some(CmaMode::Sep) => Covariance::Sep,
                _ => Covariance::Full,
            },
            popsize: d.popsize,
            sigma0: d.sigma,
            episodes: d.episodes,
            ..TrainOptions::default()
        }
    }

    /// The registry's entry of this run's strategy.
    pub fn algorithm(&self) -> &'static Algorithm {
        registry::resolve(self.algo.name(), self.cma.mode())
            .expect("a stored strategy name is checked when parsed")
    }

    /// The name policies and curves carry (`sep-cma-es`, `openai-es`, ...).
    pub fn label(&self) -> &'static str {
        self.algorithm().label
    }

    /// CMA-ES's textbook population for this network: 4 + ⌊3 ln n⌋ (29 at
    /// the paper's n = 4,803; the default is 8, docs/TRAINING.md says why).
    pub fn textbook_cma_popsize(&self) -> usize {
        let n = Mlp::count_params(&self.sizes((OBS_DIM, ACT_DIM))) as f64;
        4 + (3.0 * n.ln()).floor() as usize
    }

    /// The network a run trains, its parameters not yet set: tanh hidden
    /// layers, the output layer's activation from `output_activation`; `io`
    /// is its (inputs, outputs), [`crate::driver::policy_io`] of the config.
    pub fn network(&self, io: (usize, usize)) -> Mlp {
        let sizes = self.sizes(io);
        let mut acts = vec![Activation::Tanh; sizes.len() - 1];
        acts[sizes.len() - 2] = self.output_activation;
        Mlp::with_activations(&sizes, &acts).expect("layer widths are checked when parsed")
    }

    /// Layer sizes of the network with (inputs, outputs) `io`.
    pub fn sizes(&self, io: (usize, usize)) -> Vec<usize> {
        let mut s = vec![io.0];
        s.extend(&self.hidden);
        s.push(io.1);
        s
    }
}

/// A policy file for `params` with the run's metadata.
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
        "algorithm": opts.label(),
        "cma": opts.cma,
        "seed": opts.seed,
        "iteration": iteration,
        "fitness_mean_return": fitness,
        "git_commit": GIT_COMMIT,
        "train_options": opts,
        "config": cfg,
        // The terms the network reads, checked when it is loaded into a scenario.
        "observation": crate::driver::observation_record_for(cfg),
        // What the network drives: the formation (over fuzzy or go-to-point
        // robots) or, end to end, every robot's wheels.
        "controller": cfg.swarm.controller.name(),
    });
    PolicyFile::new(&mlp, None, meta)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped policies record the options they were trained with, as
    /// the code before the registry wrote them: they still parse, name the
    /// same algorithm and write the same values back.
    #[test]
    fn train_json_of_the_shipped_policies_still_parses() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("policies");
        let mut seen = 0;
        for e in std::fs::read_dir(&dir).unwrap() {
            let path = e.unwrap().path();
            if path.extension().is_none_or(|x| x != "json") {
                continue;
            }
            let v: serde_json::Value =
                serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
            let stored = &v["metadata"]["train_options"];
            let o: TrainOptions = serde_json::from_value(stored.clone())
                .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            assert_eq!(o.label(), v["metadata"]["algorithm"], "{}", path.display());
            let back = serde_json::to_value(&o).unwrap();
            for (k, want) in stored.as_object().unwrap() {
                let got = if k == "es" { &back["es"] } else { &back[k] };
                if k == "es" {
                    for (p, w) in want.as_object().unwrap() {
                        assert_eq!(&got[p], w, "{}: es.{p}", path.display());
                    }
                } else {
                    assert_eq!(got, want, "{}: {k}", path.display());
                }
            }
            seen += 1;
        }
        assert!(seen >= 3, "policies/*.json: {seen}");
    }

    #[test]
    fn every_ask_tell_entry_has_defaults_and_a_label() {
        for a in registry::ask_tell() {
            let o = TrainOptions::defaults(a);
            assert_eq!(o.algorithm(), a);
            let json = serde_json::to_string(&o).unwrap();
            let back: TrainOptions = serde_json::from_str(&json).unwrap();
            assert_eq!(back, o, "{}", a.name);
        }
        assert_eq!(
            TrainOptions::defaults(algorithm("sepcma")),
            TrainOptions::default()
        );
        assert!(serde_json::from_str::<Strategy>("\"nope\"").is_err());
    }
}
