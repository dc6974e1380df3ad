//! Drivers: whatever turns a scenario's observation into its action (for
//! foraging, the formation's (v_tras, v_rot, v_sca) ∈ [−1, 1]³). The learned
//! policy is one, for any scenario; the foraging scenario's scripted baseline
//! lives beside it (`task/foraging/scripted.rs`, re-exported here).
use crate::error::EnvError;
use crate::observation::{self, ObsTerm};
use crate::policy::{Mlp, ObsNorm, PackedMlp, PolicyFile, Scratch};
use crate::task::foraging::{Foraging, ACT_DIM, OBS_DIM, TERMS};

pub use crate::task::foraging::ScriptedDriver;

/// Something that drives scenario `S` (by default the foraging task).
pub trait Driver<S = Foraging> {
    /// Called at every episode start.
    fn reset(&mut self) {}
    /// The action for the current observation (`env` is there for drivers that
    /// need the config, e.g. the baseline's geometry).
    fn act(&mut self, env: &S, obs: &[f64], action: &mut [f64]);
}

/// A learned MLP policy (with its optional observation normalisation).
#[derive(Clone, Debug)]
pub struct MlpDriver {
    /// The network; private so that it cannot change under `packed`.
    mlp: Mlp,
    /// The network's weights laid out for the forward pass (same bits as
    /// `mlp.forward`), built once: the driver runs it at every macro step.
    packed: PackedMlp,
    scratch: Scratch,
    /// Observation normalisation applied before the network, if any.
    pub obs_norm: Option<ObsNorm>,
    /// The normalised observation (the network's input size).
    buf: Vec<f64>,
}

impl MlpDriver {
    /// Wrap a network for the foraging task (input [`OBS_DIM`], output [`ACT_DIM`]).
    pub fn new(mlp: Mlp, obs_norm: Option<ObsNorm>) -> Result<MlpDriver, EnvError> {
        MlpDriver::with_dims(mlp, obs_norm, OBS_DIM, ACT_DIM, "the foraging task")
    }

    /// Wrap a network for a scenario observing `obs_dim` and acting `act_dim`
    /// entries (`what` names it in the error).
    pub fn with_dims(
        mlp: Mlp,
        obs_norm: Option<ObsNorm>,
        obs_dim: usize,
        act_dim: usize,
        what: &str,
    ) -> Result<MlpDriver, EnvError> {
        if mlp.input_dim() != obs_dim || mlp.output_dim() != act_dim {
            return Err(EnvError::Invalid(format!(
                "policy network is {:?}: {what} needs {obs_dim} inputs and {act_dim} outputs",
                mlp.sizes()
            )));
        }
        Ok(MlpDriver {
            packed: PackedMlp::new(&mlp),
            scratch: Scratch::new(&mlp),
            mlp,
            obs_norm,
            buf: vec![0.0; obs_dim],
        })
    }

    /// The network.
    pub fn mlp(&self) -> &Mlp {
        &self.mlp
    }

    /// Load a policy file.
    pub fn load(path: &std::path::Path) -> Result<MlpDriver, EnvError> {
        MlpDriver::from_file(&PolicyFile::load(path)?)
    }

    /// The driver of a policy file already read, for the foraging task: the
    /// file's observation record must be the task's terms (see
    /// [`observation::check_policy`]).
    pub fn from_file(f: &PolicyFile) -> Result<MlpDriver, EnvError> {
        MlpDriver::for_terms(f, TERMS, ACT_DIM, "the foraging task")
    }

    /// The driver of a policy file for a scenario with these observation terms
    /// and `act_dim` actions; a policy trained on other terms is an error.
    pub fn for_terms<S>(
        f: &PolicyFile,
        terms: &[ObsTerm<S>],
        act_dim: usize,
        what: &str,
    ) -> Result<MlpDriver, EnvError> {
        observation::check_policy(f, terms)?;
        MlpDriver::with_dims(f.mlp()?, f.obs_norm.clone(), terms.len(), act_dim, what)
    }
}

/// Where the shipped policy lives in a checkout: the default `--policy`.
pub const PAPER_POLICY_PATH: &str = "policies/paper.json";

/// The shipped policy (`policies/paper.json`), compiled in so that an installed
/// `forage eval` runs from any folder (issue #21).
pub const PAPER_POLICY_JSON: &str = include_str!("../../../policies/paper.json");

/// The policy at `path`; without a path, [`PAPER_POLICY_PATH`] under the
/// current folder if there is such a file (a checkout: what the command always
/// did), else the copy compiled in. Also returns how reports name it: the path,
/// or `policies/paper.json (built in)`.
pub fn load_policy_or_shipped(
    path: Option<&std::path::Path>,
) -> Result<(PolicyFile, String), EnvError> {
    let checkout = std::path::Path::new(PAPER_POLICY_PATH);
    let (f, label) = match path {
        Some(p) => (PolicyFile::load(p)?, p.display().to_string()),
        None if checkout.is_file() => (PolicyFile::load(checkout)?, PAPER_POLICY_PATH.into()),
        None => {
            let label = format!("{PAPER_POLICY_PATH} (built in)");
            let f = PolicyFile::from_json(PAPER_POLICY_JSON, std::path::Path::new(&label))?;
            (f, label)
        }
    };
    // Every caller drives the foraging task with it: refuse other terms here,
    // with the file named.
    observation::check_policy(&f, TERMS).map_err(|e| e.context(&label))?;
    Ok((f, label))
}

impl MlpDriver {
    /// Nothing to reset: a feed-forward policy keeps no state between steps.
    /// (Inherent, so that `driver.reset()` needs no scenario type: the driver
    /// drives any scenario.)
    pub fn reset(&mut self) {}

    /// The action for `obs` (normalised first, if the policy says so): what the
    /// driver does, needing no env.
    pub fn action(&mut self, obs: &[f64], action: &mut [f64]) {
        match &self.obs_norm {
            Some(n) => {
                n.apply(obs, &mut self.buf);
                self.packed
                    .forward_with(&mut self.scratch, &self.buf, action);
            }
            None => self.packed.forward_with(&mut self.scratch, obs, action),
        }
    }
}

impl<S> Driver<S> for MlpDriver {
    fn act(&mut self, _env: &S, obs: &[f64], action: &mut [f64]) {
        self.action(obs, action);
    }
}
