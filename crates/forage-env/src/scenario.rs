//! A scenario: what a task adds to the simulated bodies (like a VMAS scenario:
//! make, reset, observe, reward, done, info). The foraging task
//! ([`crate::task::Foraging`]) is one, in one file; a second scenario starts
//! from a copy of it. The episode runner ([`crate::episode::run_episode`]) and
//! the drivers ([`crate::driver::Driver`]) take any scenario.
use crate::error::EnvError;
use crate::learn::Step;
use crate::observation::{self, ObsTerm};

/// How an episode stands after a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Done {
    /// It reached a terminal state (the task is complete).
    pub terminated: bool,
    /// It was cut off by the time limit.
    pub truncated: bool,
}

impl Done {
    /// The episode is over, either way.
    pub fn any(self) -> bool {
        self.terminated || self.truncated
    }
}

/// One task on the simulated world: its config, episode start, observation,
/// macro step, reward, end and statistics.
pub trait Scenario: Sized + 'static {
    /// Everything [`Scenario::make`] needs (for foraging: the whole scenario TOML).
    type Config;
    /// What [`Scenario::info`] reports about an episode.
    type Info;
    /// What records an episode step by step (`()` records nothing).
    type Trace: Recorder<Self> + Default;

    /// Build the scenario from its config.
    fn make(cfg: &Self::Config) -> Result<Self, EnvError>;

    /// The observation terms, in the order [`Scenario::observe`] writes them.
    fn terms(&self) -> &'static [ObsTerm<Self>];

    /// Length of the action vector.
    fn act_dim(&self) -> usize;

    /// Start an episode determined entirely by `seed` (place the bodies).
    fn reset(&mut self, seed: u64);

    /// Apply `action` and simulate one decision step.
    fn act(&mut self, action: &[f64]);

    /// The reward of the step [`Scenario::act`] just simulated (the scenario
    /// keeps its per-episode bookkeeping here).
    fn reward(&mut self) -> f64;

    /// Whether the episode is over.
    fn done(&self) -> Done;

    /// What the episode did so far.
    fn info(&self) -> Self::Info;

    /// Length of the observation vector.
    fn obs_dim(&self) -> usize {
        self.terms().len()
    }

    /// Write the observation (every term, in table order) into `obs`.
    fn observe(&self, obs: &mut [f64]) {
        observation::observe(self.terms(), self, obs);
    }

    /// Lower and upper bounds of every observation entry.
    fn observation_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        observation::bounds(self.terms(), self)
    }

    /// Give the scenario's robots a shared network to drive them end to end
    /// (issue #35); a scenario without robot-level control ignores it.
    fn set_robot_net(&mut self, _net: Option<crate::swarm::RobotNet>) {}

    /// One decision step: act, then score it and say whether the episode ended.
    fn step(&mut self, action: &[f64]) -> Step {
        self.act(action);
        let reward = self.reward();
        let d = self.done();
        Step {
            reward,
            done: d.terminated,
            truncated: d.truncated,
        }
    }
}

/// Records an episode of scenario `S` as [`crate::episode::run_episode`] runs it.
pub trait Recorder<S> {
    /// The episode (already reset) starts with this seed.
    fn begin(&mut self, env: &S, seed: u64);
    /// The instant after reset or after a step; `obs` is what the driver sees next.
    fn record(&mut self, env: &S, obs: &[f64]);
    /// The driver took `action` at the last recorded instant, earning `reward`.
    fn acted(&mut self, env: &S, action: &[f64], reward: f64);
}

/// Records nothing: the trace of a scenario that has none.
impl<S> Recorder<S> for () {
    fn begin(&mut self, _: &S, _: u64) {}
    fn record(&mut self, _: &S, _: &[f64]) {}
    fn acted(&mut self, _: &S, _: &[f64], _: f64) {}
}
