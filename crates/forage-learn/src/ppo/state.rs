//! [`PpoState`]: the learner's checkpointable state and how it is taken
//! from and put back into a [`Ppo`].

use super::{Ppo, PpoError};
use crate::env::Env;

/// Everything a PPO learner in episodic mode needs to continue exactly:
/// parameters, Adam moments, observation statistics and counters. Floats are
/// stored as their bit patterns so a JSON round trip is exact.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoState {
    /// Updates done.
    pub update: u64,
    /// Environment steps done.
    pub global_step: u64,
    /// Policy-mean network parameters (bits of f64).
    pub actor: Vec<u64>,
    /// Log standard deviations (bits).
    pub log_std: Vec<u64>,
    /// Value network parameters (bits).
    pub critic: Vec<u64>,
    /// Adam first moments over (actor, log_std, critic) (bits).
    pub adam_m: Vec<u64>,
    /// Adam second moments (bits).
    pub adam_v: Vec<u64>,
    /// Adam step count.
    pub adam_t: u64,
    /// Running observation mean (bits).
    pub obs_mean: Vec<u64>,
    /// Running observation variance (bits).
    pub obs_var: Vec<u64>,
    /// Running observation count (bits).
    pub obs_count: u64,
}

/// The bit patterns of `v`, so that a JSON round trip is exact.
fn to_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Decodes `bits` into `out`, checking the length.
fn from_bits(bits: &[u64], out: &mut [f64], what: &'static str) -> Result<(), PpoError> {
    if bits.len() != out.len() {
        return Err(PpoError::StateLength {
            what,
            got: bits.len(),
            need: out.len(),
        });
    }
    for (o, b) in out.iter_mut().zip(bits) {
        *o = f64::from_bits(*b);
    }
    Ok(())
}

impl<E: Env + Send> Ppo<E> {
    /// The learner's state (complete in episodic mode).
    pub fn state(&self) -> PpoState {
        PpoState {
            update: self.update,
            global_step: self.global_step,
            actor: to_bits(self.actor.flat()),
            log_std: to_bits(&self.log_std),
            critic: to_bits(self.critic.flat()),
            adam_m: to_bits(&self.adam.m),
            adam_v: to_bits(&self.adam.v),
            adam_t: self.adam.t,
            obs_mean: to_bits(&self.obs_rms.mean),
            obs_var: to_bits(&self.obs_rms.var),
            obs_count: self.obs_rms.count.to_bits(),
        }
    }

    /// Continues from `state` (episodic mode only: a continuing learner's
    /// unfinished episodes are not part of the state). On error nothing changes.
    pub fn restore(&mut self, state: &PpoState) -> Result<(), PpoError> {
        if self.cfg.episodes_per_update == 0 {
            return Err(PpoError::NotEpisodic);
        }
        let (mut actor, mut critic) = (self.actor.clone(), self.critic.clone());
        let mut log_std = self.log_std.clone();
        let mut adam = self.adam.clone();
        let mut rms = self.obs_rms.clone();
        from_bits(&state.actor, actor.flat_mut(), "actor")?;
        from_bits(&state.log_std, &mut log_std, "log_std")?;
        from_bits(&state.critic, critic.flat_mut(), "critic")?;
        from_bits(&state.adam_m, &mut adam.m, "adam_m")?;
        from_bits(&state.adam_v, &mut adam.v, "adam_v")?;
        from_bits(&state.obs_mean, &mut rms.mean, "obs_mean")?;
        from_bits(&state.obs_var, &mut rms.var, "obs_var")?;
        adam.t = state.adam_t;
        rms.count = f64::from_bits(state.obs_count);
        (
            self.actor,
            self.critic,
            self.log_std,
            self.adam,
            self.obs_rms,
        ) = (actor, critic, log_std, adam, rms);
        self.update = state.update;
        self.global_step = state.global_step;
        Ok(())
    }
}
