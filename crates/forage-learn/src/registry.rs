//! The one list of training algorithms: `forage train --algo`, `forage
//! compare`, `forage study` and `forage bench` all read [`ALGORITHMS`].
//!
//! A new ask/tell strategy is its own file (options with their defaults, a
//! serde state, [`AskTell`](crate::AskTell)) plus one entry here, and its
//! hyper-parameters one field of [`Params`] (so that `forage train` has its
//! flags and `train.json` its values).

use crate::cmaes::{CmaEs, CmaMode, CmaOptions};
use crate::openai_es::{OpenAiEs, OpenAiEsOptions, OpenAiEsParams};
use crate::pgpe::{Pgpe, PgpeOptions, PgpeParams};
use crate::search::{BoxError, Search};
use crate::snes::{Snes, SnesOptions, SnesParams};
use crate::state::{load_json, JsonState};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Every strategy's hyper-parameters beyond population, step size and seed,
/// each struct from its strategy's file (flattened: one flat `es` object in
/// `train.json`, one flat set of `forage train` flags; a missing value reads
/// as its default, so older `train.json` files still parse).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "clap", derive(clap::Args))]
pub struct Params {
    /// OpenAI-ES.
    #[serde(flatten)]
    #[cfg_attr(feature = "clap", command(flatten))]
    pub es: OpenAiEsParams,
    /// PGPE.
    #[serde(flatten)]
    #[cfg_attr(feature = "clap", command(flatten))]
    pub pgpe: PgpeParams,
    /// SNES.
    #[serde(flatten)]
    #[cfg_attr(feature = "clap", command(flatten))]
    pub snes: SnesParams,
}

/// What an ask/tell strategy starts from unless told otherwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Defaults {
    /// Population λ.
    pub popsize: usize,
    /// Initial step size: σ₀, a fixed σ, or every coordinate's initial σ.
    pub sigma: f64,
    /// Fitness evaluations (episodes) each candidate is scored on.
    pub episodes: usize,
}

/// Everything a fresh search is built from.
#[derive(Clone, Copy, Debug)]
pub struct Spec<'a> {
    /// Population λ.
    pub popsize: usize,
    /// Initial step size (see [`Defaults::sigma`]).
    pub sigma: f64,
    /// Seed of the strategy's sampling.
    pub seed: u64,
    /// The hyper-parameters.
    pub params: &'a Params,
}

/// Builds a fresh search from a start point.
pub type NewSearch = fn(Vec<f64>, &Spec) -> Result<Box<dyn Search>, BoxError>;
/// Reads a search back from the file [`Search::save_in`] wrote.
pub type LoadSearch = fn(&Path) -> Result<Box<dyn Search>, BoxError>;

/// Which training loop runs an algorithm.
#[derive(Clone, Copy)]
pub enum Runs {
    /// The evolution strategies' loop: ask, score every candidate, tell.
    AskTell {
        /// A fresh search.
        new: NewSearch,
        /// A saved search.
        load: LoadSearch,
        /// Its defaults at dimension n.
        defaults: fn(usize) -> Defaults,
    },
    /// PPO's own loop (rollouts and minibatch epochs, [`crate::Ppo`]).
    Ppo,
}

/// One training algorithm.
#[derive(Clone, Copy)]
pub struct Algorithm {
    /// Its `--algo` name.
    pub name: &'static str,
    /// Other names `--algo` accepts.
    pub aliases: &'static [&'static str],
    /// The name policies, logs and curves carry.
    pub label: &'static str,
    /// Its name as the literature writes it, for titles (e.g. "sep-CMA-ES").
    pub title: &'static str,
    /// One line for `--help`.
    pub about: &'static str,
    /// Its name in `train.json`'s `algo` (CMA-ES's two covariances share one
    /// and differ by `cma`).
    pub stored: &'static str,
    /// For CMA-ES: its covariance model.
    pub cma: Option<CmaMode>,
    /// The loop that runs it.
    pub runs: Runs,
}

impl std::fmt::Debug for Algorithm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name)
    }
}

/// Equal when they are the same entry.
impl PartialEq for Algorithm {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl Eq for Algorithm {}

impl Algorithm {
    /// Whether the ask/tell loop runs it (every evolution strategy, not PPO).
    pub fn is_ask_tell(&self) -> bool {
        matches!(self.runs, Runs::AskTell { .. })
    }

    /// Its defaults at dimension `n` (`None` for PPO, whose options are its own).
    pub fn defaults(&self, n: usize) -> Option<Defaults> {
        match self.runs {
            Runs::AskTell { defaults, .. } => Some(defaults(n)),
            Runs::Ppo => None,
        }
    }
}

/// CMA-ES's defaults: the paper's λ = 8 and σ₀ = 0.1, 3 episodes a candidate
/// (the textbook 4 + ⌊3 ln n⌋ is 29 at n = 4,803; docs/TRAINING.md says why 8).
fn cma_defaults(_n: usize) -> Defaults {
    Defaults {
        popsize: 8,
        sigma: 0.1,
        episodes: 3,
    }
}

fn cma_new(mode: CmaMode, x0: Vec<f64>, s: &Spec) -> Result<Box<dyn Search>, BoxError> {
    let opts = CmaOptions {
        popsize: Some(s.popsize),
        mode,
        seed: s.seed,
    };
    Ok(Box::new(CmaEs::new(x0, s.sigma, opts)?))
}

fn cma_load(path: &Path) -> Result<Box<dyn Search>, BoxError> {
    Ok(Box::new(CmaEs::load(path)?))
}

/// A JSON strategy read back (errors name the file).
fn json_load<T: JsonState + Search + 'static>(path: &Path) -> Result<Box<dyn Search>, BoxError> {
    Ok(Box::new(load_json::<T>(path)?))
}

/// The list. The first entry whose `stored` name a `train.json` gives is
/// that name's (see [`resolve`]).
pub static ALGORITHMS: &[Algorithm] = &[
    Algorithm {
        name: "sepcma",
        aliases: &[],
        label: "sep-cma-es",
        title: "sep-CMA-ES",
        about: "sep-CMA-ES (diagonal covariance), the default: λ = 8, chosen by the 10-seed \
                study of docs/TRAINING.md (the textbook 4 + 3 ln n is 29)",
        stored: "cmaes",
        cma: Some(CmaMode::Sep),
        runs: Runs::AskTell {
            new: |x0, s| cma_new(CmaMode::Sep, x0, s),
            load: cma_load,
            defaults: cma_defaults,
        },
    },
    Algorithm {
        name: "cmaes",
        aliases: &["cma-es"],
        label: "cma-es",
        title: "CMA-ES",
        about: "CMA-ES with the full covariance, the paper's method (--preset paper for its \
                settings; --cma sep = sepcma)",
        stored: "cmaes",
        cma: Some(CmaMode::Full),
        runs: Runs::AskTell {
            new: |x0, s| cma_new(CmaMode::Full, x0, s),
            load: cma_load,
            defaults: cma_defaults,
        },
    },
    Algorithm {
        name: "es",
        aliases: &[],
        label: "openai-es",
        title: "OpenAI-ES",
        about: "OpenAI-ES (Salimans et al. 2017): mirrored, centred ranks, Adam, weight decay",
        stored: "es",
        cma: None,
        runs: Runs::AskTell {
            new: |x0, s| {
                let opts = OpenAiEsOptions {
                    popsize: s.popsize,
                    sigma: s.sigma,
                    seed: s.seed,
                    params: s.params.es.clone(),
                };
                Ok(Box::new(OpenAiEs::new(x0, opts)?))
            },
            load: json_load::<OpenAiEs>,
            defaults: |_| {
                let d = OpenAiEsOptions::default();
                Defaults {
                    popsize: d.popsize,
                    sigma: d.sigma,
                    episodes: 1,
                }
            },
        },
    },
    Algorithm {
        name: "pgpe",
        aliases: &[],
        label: "pgpe",
        title: "PGPE",
        about: "PGPE with the ClipUp optimiser (Toklu et al. 2020)",
        stored: "pgpe",
        cma: None,
        runs: Runs::AskTell {
            new: |x0, s| {
                let opts = PgpeOptions {
                    popsize: s.popsize,
                    stdev_init: s.sigma,
                    seed: s.seed,
                    params: s.params.pgpe.clone(),
                };
                Ok(Box::new(Pgpe::new(x0, opts)?))
            },
            load: json_load::<Pgpe>,
            defaults: |_| {
                let d = PgpeOptions::default();
                Defaults {
                    popsize: d.popsize,
                    sigma: d.stdev_init,
                    episodes: 1,
                }
            },
        },
    },
    Algorithm {
        name: "snes",
        aliases: &[],
        label: "snes",
        title: "SNES",
        about: "SNES, separable natural evolution strategy (Schaul et al. 2011): λ = 4 + 3 ln n, \
                η_μ = 1, η_σ = (3 + ln n)/(5 √n)",
        stored: "snes",
        cma: None,
        runs: Runs::AskTell {
            new: |x0, s| {
                let opts = SnesOptions {
                    popsize: Some(s.popsize),
                    sigma_init: s.sigma,
                    seed: s.seed,
                    params: s.params.snes.clone(),
                };
                Ok(Box::new(Snes::new(x0, opts)?))
            },
            load: json_load::<Snes>,
            defaults: |n| Defaults {
                popsize: crate::snes::default_popsize(n),
                sigma: SnesOptions::default().sigma_init,
                episodes: 3,
            },
        },
    },
    Algorithm {
        name: "ppo",
        aliases: &[],
        label: "ppo",
        title: "PPO",
        about: "PPO, the comparison (docs/PPO.md)",
        stored: "ppo",
        cma: None,
        runs: Runs::Ppo,
    },
];

/// The algorithm `--algo name` (or an alias) names.
pub fn find(name: &str) -> Option<&'static Algorithm> {
    ALGORITHMS
        .iter()
        .find(|a| a.name == name || a.aliases.contains(&name))
}

/// The algorithm of a `train.json`: its `algo` and, for CMA-ES, its covariance.
pub fn resolve(stored: &str, cma: CmaMode) -> Option<&'static Algorithm> {
    ALGORITHMS
        .iter()
        .find(|a| a.stored == stored && a.cma.is_none_or(|m| m == cma))
}

/// The ask/tell strategies, in list order.
pub fn ask_tell() -> impl Iterator<Item = &'static Algorithm> {
    ALGORITHMS.iter().filter(|a| a.is_ask_tell())
}

#[cfg(feature = "clap")]
impl clap::ValueEnum for Algorithm {
    fn value_variants<'a>() -> &'a [Self] {
        ALGORITHMS
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(
            clap::builder::PossibleValue::new(self.name)
                .aliases(self.aliases.iter().copied())
                .help(self.about),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_train_json_names_resolve() {
        for (i, a) in ALGORITHMS.iter().enumerate() {
            for b in &ALGORITHMS[..i] {
                assert_ne!(a.name, b.name);
                assert!(!b.aliases.contains(&a.name));
            }
            assert_eq!(find(a.name), Some(a));
            assert_eq!(resolve(a.stored, a.cma.unwrap_or(CmaMode::Full)), Some(a));
        }
        assert_eq!(find("cma-es").unwrap().name, "cmaes");
    }

    #[test]
    fn every_ask_tell_entry_builds_saves_and_loads_its_search() {
        let dir = std::env::temp_dir().join(format!("forage-registry-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let params = Params::default();
        for a in ask_tell() {
            let Runs::AskTell {
                new,
                load,
                defaults,
            } = a.runs
            else {
                unreachable!()
            };
            let d = defaults(12);
            let spec = Spec {
                popsize: 4,
                sigma: d.sigma,
                seed: 3,
                params: &params,
            };
            let mut s = new(vec![0.5; 12], &spec).unwrap();
            let pop = s.ask();
            assert_eq!(pop.len(), 4, "{}", a.name);
            let f: Vec<f64> = pop.iter().map(|x| x.iter().map(|v| v * v).sum()).collect();
            s.tell(&f).unwrap();
            let sub = dir.join(a.name);
            std::fs::create_dir_all(&sub).unwrap();
            let file = s.save_in(&sub, 1).unwrap();
            let mut r = load(&sub.join(&file)).unwrap();
            assert_eq!(r.mean(), s.mean(), "{}", a.name);
            assert_eq!(r.ask(), s.ask(), "{}", a.name);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}
