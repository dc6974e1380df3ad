//! Drivers: whatever turns a scenario's observation into its action (for
//! foraging, the formation's (v_tras, v_rot, v_sca) ∈ [−1, 1]³). The learned
//! policy is one, for any scenario; the foraging scenario's scripted baseline
//! lives beside it (`task/foraging/scripted.rs`, re-exported here).
use crate::error::EnvError;
use crate::observation::{self, ObsTerm};
use crate::policy::{Mlp, ObsNorm, PackedMlp, PolicyFile, Scratch};
use crate::scenario::Scenario;
use crate::swarm::end_to_end::{robot_obs_dim, robot_obs_names, ROBOT_ACT_DIM, ROBOT_TERMS};
use crate::swarm::{LowerLayer, RobotNet};
use crate::task::foraging::{Foraging, ACT_DIM, OBS_DIM, TERMS};

pub use crate::task::foraging::ScriptedDriver;

/// Something that drives scenario `S` (by default the foraging task).
pub trait Driver<S = Foraging> {
    /// Called at every episode start, before the scenario is reset: a driver
    /// that is a robot-level network installs it ([`Scenario::set_robot_net`]).
    fn attach(&self, _env: &mut S) {}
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
    /// An end-to-end policy: the network every robot runs (installed in the
    /// scenario at each episode start); the formation's action is then 0.
    robot: Option<RobotNet>,
}

/// The `metadata.controller` value of an end-to-end policy file; files
/// without it drive the formation.
pub const END_TO_END: &str = "end-to-end";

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
            robot: None,
        })
    }

    /// An end-to-end driver: `mlp` drives every robot's wheels from its own
    /// sensing (robots with `beams` LiDAR beams; see `swarm/end_to_end.rs`).
    pub fn end_to_end(
        mlp: Mlp,
        obs_norm: Option<ObsNorm>,
        beams: usize,
    ) -> Result<MlpDriver, EnvError> {
        let robot = RobotNet::new(&mlp, obs_norm.clone(), beams)?;
        Ok(MlpDriver {
            packed: PackedMlp::new(&mlp),
            scratch: Scratch::new(&mlp),
            buf: vec![0.0; mlp.input_dim()],
            mlp,
            obs_norm,
            robot: Some(robot),
        })
    }

    /// The lower layer this policy needs: end-to-end for a robot network; a
    /// formation policy runs over either of the others.
    pub fn is_end_to_end(&self) -> bool {
        self.robot.is_some()
    }

    /// [`MlpDriver::check_layer`] for the lower layer and robots of `cfg`,
    /// and a formation policy refused where the robots follow no formation.
    pub fn check_config(&self, cfg: &crate::config::Config, label: &str) -> Result<(), EnvError> {
        if !self.is_end_to_end() && !cfg.swarm.slots.is_formation() {
            return Err(EnvError::Invalid(format!(
                "{label}: the policy moves the U, and swarm.slots = \"{}\" robots follow no \
                 formation (use slots = \"formation\", the default)",
                cfg.swarm.slots.name()
            )));
        }
        self.check_layer(
            cfg.swarm.controller,
            cfg.world.lidar.angles_deg.len(),
            label,
        )
    }

    /// Refuse to run this policy over the wrong lower layer (`layer`, robots
    /// with `beams` beams); `label` names the policy in the error.
    pub fn check_layer(
        &self,
        layer: LowerLayer,
        beams: usize,
        label: &str,
    ) -> Result<(), EnvError> {
        let e2e = layer == LowerLayer::EndToEnd;
        if self.is_end_to_end() && !e2e {
            return Err(EnvError::Invalid(format!(
                "{label}: the policy drives robots end to end; run it with --controller end-to-end \
                 (`[swarm] controller = \"end-to-end\"`), not over the {} layer",
                layer.name()
            )));
        }
        if !self.is_end_to_end() && e2e {
            return Err(EnvError::Invalid(format!(
                "{label}: the policy moves the formation (hybrid); the end-to-end layer needs a \
                 policy trained with --controller end-to-end"
            )));
        }
        if e2e && self.mlp.input_dim() != robot_obs_dim(beams) {
            return Err(EnvError::Invalid(format!(
                "{label}: the end-to-end network reads {} inputs; robots with {beams} LiDAR \
                 beams give {}",
                self.mlp.input_dim(),
                robot_obs_dim(beams)
            )));
        }
        Ok(())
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
        if is_end_to_end_file(f) {
            let mlp = f.mlp()?;
            let beams = mlp.input_dim().saturating_sub(ROBOT_TERMS.len());
            check_names(f, &robot_obs_names(beams))?;
            if mlp.output_dim() != ROBOT_ACT_DIM {
                return Err(EnvError::Invalid(format!(
                    "end-to-end policy network is {:?}: expected {ROBOT_ACT_DIM} outputs (left, right wheel)",
                    mlp.sizes()
                )));
            }
            return MlpDriver::end_to_end(mlp, f.obs_norm.clone(), beams);
        }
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
    // with the file named (an end-to-end file records the robots' terms,
    // checked when its driver is made).
    if !is_end_to_end_file(&f) {
        observation::check_policy(&f, TERMS).map_err(|e| e.context(&label))?;
    }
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

impl<S: Scenario> Driver<S> for MlpDriver {
    fn attach(&self, env: &mut S) {
        if self.robot.is_some() {
            env.set_robot_net(self.robot.clone());
        }
    }

    fn act(&mut self, _env: &S, obs: &[f64], action: &mut [f64]) {
        if self.robot.is_some() {
            // The robots drive themselves; the formation stays put.
            action.fill(0.0);
            return;
        }
        self.action(obs, action);
    }
}

/// A policy's (inputs, outputs) for this config: the formation's observation
/// and action, or a robot's under the end-to-end layer.
pub fn policy_io(cfg: &crate::config::Config) -> (usize, usize) {
    match cfg.swarm.controller {
        LowerLayer::EndToEnd => (
            robot_obs_dim(cfg.world.lidar.angles_deg.len()),
            ROBOT_ACT_DIM,
        ),
        _ => (OBS_DIM, ACT_DIM),
    }
}

/// What a policy trained on this config records as `metadata.observation`.
pub fn observation_record_for(cfg: &crate::config::Config) -> serde_json::Value {
    match cfg.swarm.controller {
        LowerLayer::EndToEnd => {
            serde_json::json!(robot_obs_names(cfg.world.lidar.angles_deg.len()))
        }
        _ => crate::task::foraging::observation_record(),
    }
}

/// The driver of a network being trained over `layer` for robots with
/// `beams` beams (parameters set): end-to-end or a formation policy.
pub fn training_driver(
    layer: LowerLayer,
    mlp: Mlp,
    obs_norm: Option<ObsNorm>,
    beams: usize,
) -> MlpDriver {
    match layer {
        LowerLayer::EndToEnd => MlpDriver::end_to_end(mlp, obs_norm, beams),
        _ => MlpDriver::new(mlp, obs_norm),
    }
    .expect("the trainer sizes the network for its config")
}

/// Whether a policy file is an end-to-end robot network (`metadata.controller`).
pub fn is_end_to_end_file(f: &PolicyFile) -> bool {
    f.metadata["controller"].as_str() == Some(END_TO_END)
}

/// An end-to-end file's recorded observation must be the robot's entries.
fn check_names(f: &PolicyFile, want: &[String]) -> Result<(), EnvError> {
    let got = observation::policy_terms(f)?;
    if got == want {
        return Ok(());
    }
    Err(EnvError::Invalid(format!(
        "the end-to-end policy was trained on the robot observation [{}] but these robots \
         observe [{}]: retrain it for them",
        got.join(", "),
        want.join(", ")
    )))
}
