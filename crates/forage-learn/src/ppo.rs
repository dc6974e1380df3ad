//! PPO with the clipped surrogate objective (Schulman et al. 2017), after
//! CleanRL's `ppo_continuous_action.py`: a Gaussian policy whose mean is an
//! [`Mlp`] and whose log-std is a state-independent parameter vector, a
//! separate value network, GAE, observation and advantage normalisation,
//! global gradient-norm clipping and Adam, several epochs of shuffled
//! minibatches per rollout.
//!
//! Differences from CleanRL, on purpose: gradients come from the MLP's
//! hand-written backward pass; rewards are scaled by a constant
//! (`reward_scale`) instead of a running normaliser; at a time-limit
//! truncation the value of the final observation is bootstrapped into the
//! last reward (CleanRL treats truncation as termination).
//!
//! Two rollout modes. *Continuing* (CleanRL's): every environment runs
//! `num_steps` steps per update and carries its unfinished episode over to
//! the next update. *Episodic* (`episodes_per_update > 0`): every update runs
//! that many whole episodes, each from a reset with a seed from (update,
//! episode index); nothing of an episode outlives its update, so the learner's
//! whole state is [`PpoState`] and a run resumed from it continues exactly
//! as if it had never stopped.
//!
//! Determinism: each environment (continuing) or episode (episodic) runs with
//! its own RNG stream derived from (seed, update, index), in parallel with
//! rayon; minibatch shuffling uses a stream derived from (seed, update);
//! everything else is sequential, so a seed fixes the whole run for any
//! thread count.

use crate::env::Env;
use forage_policy::{Activation, BatchWorkspace, Mlp, ObsNorm, PolicyFile, Scratch};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use std::sync::Arc;

/// Every PPO hyper-parameter, with the paper's (γ, λ, lr) and CleanRL's
/// defaults for the rest.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PpoConfig {
    /// Seed of everything random (initialisation, action noise, minibatches, episodes).
    pub seed: u64,
    /// Environments stepped in parallel.
    pub num_envs: usize,
    /// Steps per environment per rollout (batch = num_envs × num_steps); in
    /// episodic mode the longest episode (longer ones are cut and bootstrapped
    /// like a time limit).
    pub num_steps: usize,
    /// 0: continuing rollouts. Otherwise episodic mode: each update runs this
    /// many whole episodes from reset (spread over `num_envs` environments;
    /// the result does not depend on `num_envs`), so the batch size varies.
    pub episodes_per_update: usize,
    /// Total environment steps of the run (for learning-rate annealing).
    pub total_timesteps: u64,
    /// Adam learning rate (paper: 3·10⁻⁴).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 over the run.
    pub anneal_lr: bool,
    /// Discount factor γ (paper: 0.995).
    pub gamma: f64,
    /// GAE λ (paper: 0.95).
    pub gae_lambda: f64,
    /// Epochs over each rollout.
    pub update_epochs: usize,
    /// Minibatches per epoch.
    pub num_minibatches: usize,
    /// Surrogate clipping coefficient ε.
    pub clip_coef: f64,
    /// Clip the value loss around the old values too.
    pub clip_vloss: bool,
    /// Normalise advantages per minibatch.
    pub norm_adv: bool,
    /// Normalise observations with running statistics (clipped to ±10).
    pub norm_obs: bool,
    /// Entropy bonus coefficient.
    pub ent_coef: f64,
    /// Value-loss coefficient.
    pub vf_coef: f64,
    /// Global gradient-norm clip.
    pub max_grad_norm: f64,
    /// Rewards are multiplied by this before GAE (returns are reported
    /// unscaled); keeps value targets near unit size without running state.
    pub reward_scale: f64,
    /// Initial log standard deviation of the Gaussian policy.
    pub init_log_std: f64,
    /// Hidden layer sizes of both the policy mean and the value network.
    pub hidden: Vec<usize>,
    /// Adam ε (CleanRL uses 1e-5).
    pub adam_eps: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        PpoConfig {
            seed: 1,
            num_envs: 8,
            num_steps: 256,
            episodes_per_update: 0,
            total_timesteps: 1_000_000,
            learning_rate: 3e-4,
            anneal_lr: true,
            gamma: 0.995,
            gae_lambda: 0.95,
            update_epochs: 10,
            num_minibatches: 32,
            clip_coef: 0.2,
            clip_vloss: true,
            norm_adv: true,
            norm_obs: true,
            ent_coef: 0.0,
            vf_coef: 0.5,
            max_grad_norm: 0.5,
            reward_scale: 1.0,
            init_log_std: 0.0,
            hidden: vec![64, 64],
            adam_eps: 1e-5,
        }
    }
}

/// Generalised advantage estimation over one environment's segment.
///
/// `ends[t]` says the episode ended after step t (terminal or truncated;
/// for truncation the caller has already added γ·V(final obs) to
/// `rewards[t]`), `last_value` is V of the observation after the segment.
/// Returns (advantages, returns = advantages + values).
pub fn gae(
    rewards: &[f64],
    values: &[f64],
    ends: &[bool],
    last_value: f64,
    gamma: f64,
    lambda: f64,
) -> (Vec<f64>, Vec<f64>) {
    let n = rewards.len();
    let mut adv = vec![0.0; n];
    let mut next_adv = 0.0;
    for t in (0..n).rev() {
        let nonterminal = if ends[t] { 0.0 } else { 1.0 };
        let next_value = if t + 1 == n {
            last_value
        } else {
            values[t + 1]
        };
        let delta = rewards[t] + gamma * next_value * nonterminal - values[t];
        next_adv = delta + gamma * lambda * nonterminal * next_adv;
        adv[t] = next_adv;
    }
    let ret = adv.iter().zip(values).map(|(a, v)| a + v).collect();
    (adv, ret)
}

/// Clipped surrogate loss of one sample, `max(−A·r, −A·clip(r, 1−ε, 1+ε))`
/// with `r = exp(logp − old_logp)`, and its derivative w.r.t. `logp`.
pub fn clipped_surrogate(logp: f64, old_logp: f64, adv: f64, clip: f64) -> (f64, f64) {
    let r = (logp - old_logp).exp();
    let unclipped = -adv * r;
    let clipped = -adv * r.clamp(1.0 - clip, 1.0 + clip);
    if unclipped >= clipped {
        // Unclipped branch active: d(−A r)/dlogp = −A r.
        (unclipped, -adv * r)
    } else {
        // The clipped branch is constant in logp.
        (clipped, 0.0)
    }
}

/// Running mean and variance (parallel Welford, as gym's `RunningMeanStd`).
#[derive(Clone, Debug, PartialEq)]
struct RunningMeanStd {
    mean: Vec<f64>,
    var: Vec<f64>,
    count: f64,
}

impl RunningMeanStd {
    fn new(n: usize) -> Self {
        RunningMeanStd {
            mean: vec![0.0; n],
            var: vec![1.0; n],
            count: 1e-4,
        }
    }

    /// Merges a batch of rows (`data` is rows × n).
    fn update(&mut self, data: &[f64], n: usize) {
        let rows = data.len() / n;
        if rows == 0 {
            return;
        }
        let bc = rows as f64;
        for d in 0..n {
            let mut m = 0.0;
            for r in 0..rows {
                m += data[r * n + d];
            }
            m /= bc;
            let mut v = 0.0;
            for r in 0..rows {
                v += (data[r * n + d] - m).powi(2);
            }
            v /= bc;
            let delta = m - self.mean[d];
            let tot = self.count + bc;
            self.mean[d] += delta * bc / tot;
            let m2 = self.var[d] * self.count + v * bc + delta * delta * self.count * bc / tot;
            self.var[d] = m2 / tot;
        }
        self.count += bc;
    }

    fn obs_norm(&self) -> ObsNorm {
        ObsNorm {
            mean: self.mean.clone(),
            std: self.var.iter().map(|v| (v + 1e-8).sqrt()).collect(),
            clip: Some(10.0),
        }
    }
}

/// Adam over one flat parameter vector.
#[derive(Clone, Debug, PartialEq)]
struct Adam {
    m: Vec<f64>,
    v: Vec<f64>,
    t: u64,
}

impl Adam {
    fn new(n: usize) -> Self {
        Adam {
            m: vec![0.0; n],
            v: vec![0.0; n],
            t: 0,
        }
    }

    fn step(&mut self, params: &mut [f64], grad: &[f64], lr: f64, eps: f64) {
        let (b1, b2) = (0.9f64, 0.999f64);
        self.t += 1;
        let bc1 = 1.0 - b1.powi(self.t as i32);
        let bc2 = 1.0 - b2.powi(self.t as i32);
        for i in 0..params.len() {
            self.m[i] = b1 * self.m[i] + (1.0 - b1) * grad[i];
            self.v[i] = b2 * self.v[i] + (1.0 - b2) * grad[i] * grad[i];
            let mhat = self.m[i] / bc1;
            let vhat = self.v[i] / bc2;
            params[i] -= lr * mhat / (vhat.sqrt() + eps);
        }
    }
}

/// Statistics of one [`Ppo::update`].
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct UpdateStats {
    /// Environment steps so far.
    pub global_step: u64,
    /// Episodes that ended during this rollout.
    pub episodes: usize,
    /// Mean return of those episodes (NaN if none ended).
    pub mean_return: f64,
    /// Total loss of the last minibatch.
    pub loss: f64,
    /// Policy (surrogate) loss of the last minibatch.
    pub pg_loss: f64,
    /// Value loss of the last minibatch.
    pub v_loss: f64,
    /// Approximate KL(old‖new) over the last epoch.
    pub approx_kl: f64,
    /// Fraction of samples whose ratio was clipped, last epoch.
    pub clip_frac: f64,
    /// Mean policy standard deviation.
    pub std: f64,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Environment steps of this update (its batch size).
    pub env_steps: u64,
    /// Returns of the episodes that ended during this rollout, in order.
    pub episode_returns: Vec<f64>,
    /// Their lengths (steps).
    pub episode_lengths: Vec<usize>,
    /// Whether each ended in a terminal state (not a time limit or a cut).
    pub episode_terminated: Vec<bool>,
}

/// Seed of episode `k` (0-based) of update `u` (1-based) in episodic mode.
pub type EpisodeSeeder = Arc<dyn Fn(u64, u64) -> u64 + Send + Sync>;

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

fn to_bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Decodes `bits` into `out`, checking the length.
fn from_bits(bits: &[u64], out: &mut [f64], what: &str) -> Result<(), String> {
    if bits.len() != out.len() {
        return Err(format!(
            "PPO state: `{what}` has {} values, this learner needs {}",
            bits.len(),
            out.len()
        ));
    }
    for (o, b) in out.iter_mut().zip(bits) {
        *o = f64::from_bits(*b);
    }
    Ok(())
}

/// One environment with its persistent episode state.
struct Worker<E> {
    env: E,
    obs: Vec<f64>,
    index: usize,
    episodes: u64,
    ep_return: f64,
    ep_len: usize,
}

/// One environment's rollout segment.
#[derive(Default)]
struct Segment {
    obs: Vec<f64>,
    actions: Vec<f64>,
    logp: Vec<f64>,
    values: Vec<f64>,
    rewards: Vec<f64>,
    ends: Vec<bool>,
    last_value: f64,
    raw_obs: Vec<f64>,
    finished_returns: Vec<f64>,
    finished_lengths: Vec<usize>,
    finished_terminated: Vec<bool>,
    /// Episode index within the update (episodic mode), for ordering.
    episode: usize,
}

/// The networks and buffers one rollout thread acts with.
struct Actor<'a> {
    actor: &'a Mlp,
    critic: &'a Mlp,
    log_std: &'a [f64],
    norm: Option<&'a ObsNorm>,
    sa: Scratch,
    sc: Scratch,
    x: Vec<f64>,
    mu: Vec<f64>,
    a: Vec<f64>,
}

impl<'a> Actor<'a> {
    fn new(actor: &'a Mlp, critic: &'a Mlp, log_std: &'a [f64], norm: Option<&'a ObsNorm>) -> Self {
        Actor {
            sa: Scratch::new(actor),
            sc: Scratch::new(critic),
            x: vec![0.0; actor.input_dim()],
            mu: vec![0.0; actor.output_dim()],
            a: vec![0.0; actor.output_dim()],
            actor,
            critic,
            log_std,
            norm,
        }
    }

    fn normalise(&mut self, obs: &[f64]) {
        match self.norm {
            Some(n) => n.apply(obs, &mut self.x),
            None => self.x.copy_from_slice(obs),
        }
    }

    /// V(obs).
    fn value(&mut self, obs: &[f64]) -> f64 {
        self.normalise(obs);
        let mut v = [0.0];
        self.critic.forward_with(&mut self.sc, &self.x, &mut v);
        v[0]
    }

    /// Samples an action for `obs` into `self.a` and records the sample
    /// (observation, action, log-probability, value) in `s`.
    fn act(&mut self, obs: &[f64], rng: &mut ChaCha8Rng, s: &mut Segment) {
        self.normalise(obs);
        let mut v = [0.0];
        self.actor.forward_with(&mut self.sa, &self.x, &mut self.mu);
        self.critic.forward_with(&mut self.sc, &self.x, &mut v);
        for d in 0..self.a.len() {
            let e: f64 = StandardNormal.sample(rng);
            self.a[d] = self.mu[d] + self.log_std[d].exp() * e;
        }
        s.obs.extend_from_slice(&self.x);
        s.raw_obs.extend_from_slice(obs);
        s.actions.extend_from_slice(&self.a);
        s.logp.push(gaussian_logp(&self.a, &self.mu, self.log_std));
        s.values.push(v[0]);
    }
}

/// SplitMix64 finaliser: decorrelates seeds built from small integers.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

const LOG_2PI: f64 = 1.837_877_066_409_345_5;

/// The PPO learner.
pub struct Ppo<E: Env> {
    cfg: PpoConfig,
    actor: Mlp,
    log_std: Vec<f64>,
    critic: Mlp,
    adam: Adam,
    obs_rms: RunningMeanStd,
    workers: Vec<Worker<E>>,
    seeder: EpisodeSeeder,
    update: u64,
    global_step: u64,
}

impl<E: Env + Send> Ppo<E> {
    /// A learner with `cfg.num_envs` environments made by `make_env(i)`.
    pub fn new(cfg: PpoConfig, make_env: impl Fn(usize) -> E) -> Result<Ppo<E>, String> {
        if cfg.num_envs == 0 || cfg.num_steps == 0 || cfg.num_minibatches == 0 {
            return Err("num_envs, num_steps and num_minibatches must be positive".into());
        }
        if cfg.episodes_per_update == 0 && cfg.num_envs * cfg.num_steps < cfg.num_minibatches {
            return Err("batch (num_envs × num_steps) is smaller than num_minibatches".into());
        }
        let probe = make_env(0);
        let (od, ad) = (probe.obs_dim(), probe.act_dim());
        drop(probe);
        let mut sizes = vec![od];
        sizes.extend(&cfg.hidden);
        sizes.push(ad);
        let mut actor = Mlp::try_new(&sizes).map_err(|e| format!("policy network: {e}"))?;
        actor.init(mix(cfg.seed ^ 0xA));
        let mut vsizes = sizes.clone();
        *vsizes.last_mut().expect("non-empty") = 1;
        let mut acts = vec![Activation::Tanh; vsizes.len() - 1];
        *acts.last_mut().expect("non-empty") = Activation::Linear;
        let mut critic =
            Mlp::with_activations(&vsizes, &acts).map_err(|e| format!("value network: {e}"))?;
        critic.init(mix(cfg.seed ^ 0xC));
        // The value head starts at Glorot × 0.01 like the actor's; CleanRL
        // uses gain 1 for the critic, so rescale its last layer back up.
        let off = critic.layer_offset(critic.n_layers() - 1);
        let last_w = vsizes[vsizes.len() - 2];
        for w in &mut critic.flat_mut()[off..off + last_w] {
            *w *= 100.0;
        }
        let n_params = actor.n_params() + ad + critic.n_params();
        let mut workers: Vec<Worker<E>> = (0..cfg.num_envs)
            .map(|i| Worker {
                env: make_env(i),
                obs: vec![0.0; od],
                index: i,
                episodes: 0,
                ep_return: 0.0,
                ep_len: 0,
            })
            .collect();
        if cfg.episodes_per_update == 0 {
            for w in &mut workers {
                let seed = mix(mix(cfg.seed) ^ mix(w.index as u64 + 1) ^ mix(w.episodes));
                w.env.reset(seed, &mut w.obs);
            }
        }
        let run_seed = cfg.seed;
        Ok(Ppo {
            log_std: vec![cfg.init_log_std; ad],
            adam: Adam::new(n_params),
            obs_rms: RunningMeanStd::new(od),
            seeder: Arc::new(move |u, k| mix(mix(run_seed ^ 0xD) ^ mix(u) ^ mix(k + 1))),
            actor,
            critic,
            workers,
            update: 0,
            global_step: 0,
            cfg,
        })
    }

    /// The policy's mean network (what evaluation runs).
    pub fn actor(&self) -> &Mlp {
        &self.actor
    }

    /// The state-independent log standard deviations.
    pub fn log_std(&self) -> &[f64] {
        &self.log_std
    }

    /// The observation normalisation in use (identity if disabled).
    pub fn obs_norm(&self) -> Option<ObsNorm> {
        self.cfg.norm_obs.then(|| self.obs_rms.obs_norm())
    }

    /// The mean network and normalisation as a policy file.
    pub fn policy_file(&self, metadata: serde_json::Value) -> PolicyFile {
        PolicyFile::new(&self.actor, self.obs_norm(), metadata)
    }

    /// Environment steps so far.
    pub fn global_step(&self) -> u64 {
        self.global_step
    }

    /// Updates done so far.
    pub fn updates(&self) -> u64 {
        self.update
    }

    /// The hyper-parameters.
    pub fn config(&self) -> &PpoConfig {
        &self.cfg
    }

    /// Replaces how episodic mode seeds its episodes (e.g. with the host
    /// application's seed scheme); `f(update, k)`, update 1-based.
    pub fn set_episode_seeder(&mut self, f: EpisodeSeeder) {
        self.seeder = f;
    }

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
    pub fn restore(&mut self, state: &PpoState) -> Result<(), String> {
        if self.cfg.episodes_per_update == 0 {
            return Err(
                "PPO state can only be restored in episodic mode (episodes_per_update > 0)".into(),
            );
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

    /// Collects one rollout from every environment (in parallel) and trains on it.
    pub fn update(&mut self) -> UpdateStats {
        let cfg = self.cfg.clone();
        let lr = if !cfg.anneal_lr {
            cfg.learning_rate
        } else if cfg.episodes_per_update > 0 {
            // Batches vary in size: anneal over environment steps.
            let frac = self.global_step as f64 / cfg.total_timesteps.max(1) as f64;
            cfg.learning_rate * (1.0 - frac).max(0.0)
        } else {
            let num_updates = (cfg.total_timesteps / (cfg.num_envs * cfg.num_steps) as u64).max(1);
            cfg.learning_rate * (1.0 - self.update as f64 / num_updates as f64).max(0.0)
        };
        let norm = self.obs_norm();
        let segments = if cfg.episodes_per_update > 0 {
            self.collect_episodes(norm.as_ref())
        } else {
            self.collect(norm.as_ref())
        };
        self.update += 1;
        let batch: usize = segments.iter().map(|s| s.rewards.len()).sum();
        self.global_step += batch as u64;
        let mut rng = ChaCha8Rng::seed_from_u64(mix(cfg.seed ^ 0xB) ^ mix(self.update));

        // Flatten in env (or episode) order; GAE per segment.
        let (od, ad) = (self.actor.input_dim(), self.actor.output_dim());
        let mut b_obs = Vec::with_capacity(batch * od);
        let mut b_act = Vec::with_capacity(batch * ad);
        let (mut b_logp, mut b_val, mut b_adv, mut b_ret) = (
            Vec::with_capacity(batch),
            Vec::with_capacity(batch),
            Vec::new(),
            Vec::new(),
        );
        let mut finished = Vec::new();
        let (mut lengths, mut terminated) = (Vec::new(), Vec::new());
        let mut raw = Vec::with_capacity(batch * od);
        for s in &segments {
            let (adv, ret) = gae(
                &s.rewards,
                &s.values,
                &s.ends,
                s.last_value,
                cfg.gamma,
                cfg.gae_lambda,
            );
            b_obs.extend_from_slice(&s.obs);
            b_act.extend_from_slice(&s.actions);
            b_logp.extend_from_slice(&s.logp);
            b_val.extend_from_slice(&s.values);
            b_adv.extend(adv);
            b_ret.extend(ret);
            finished.extend_from_slice(&s.finished_returns);
            lengths.extend_from_slice(&s.finished_lengths);
            terminated.extend_from_slice(&s.finished_terminated);
            raw.extend_from_slice(&s.raw_obs);
        }
        if cfg.norm_obs {
            self.obs_rms.update(&raw, od);
        }

        let mb = (batch / cfg.num_minibatches).max(1);
        let na = self.actor.n_params();
        let nc = self.critic.n_params();
        let mut grad = vec![0.0; na + ad + nc];
        let mut idx: Vec<usize> = (0..batch).collect();
        let mut stats = UpdateStats {
            global_step: self.global_step,
            episodes: finished.len(),
            mean_return: if finished.is_empty() {
                f64::NAN
            } else {
                finished.iter().sum::<f64>() / finished.len() as f64
            },
            learning_rate: lr,
            env_steps: batch as u64,
            episode_lengths: lengths,
            episode_terminated: terminated,
            ..Default::default()
        };
        let mut x = vec![0.0; mb * od];
        for _epoch in 0..cfg.update_epochs {
            // Fisher–Yates with the learner's RNG.
            for i in (1..batch).rev() {
                let j = rng.random_range(0..=i);
                idx.swap(i, j);
            }
            let (mut kl_sum, mut clipped, mut seen) = (0.0, 0usize, 0usize);
            for chunk in idx.chunks_exact(mb) {
                for (r, &i) in chunk.iter().enumerate() {
                    x[r * od..(r + 1) * od].copy_from_slice(&b_obs[i * od..(i + 1) * od]);
                }
                let mut adv: Vec<f64> = chunk.iter().map(|&i| b_adv[i]).collect();
                if cfg.norm_adv && mb > 1 {
                    let m = adv.iter().sum::<f64>() / mb as f64;
                    let var = adv.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (mb - 1) as f64;
                    let sd = var.sqrt() + 1e-8;
                    for a in &mut adv {
                        *a = (*a - m) / sd;
                    }
                }
                let batch_data = Minibatch {
                    obs: &x,
                    actions: chunk
                        .iter()
                        .flat_map(|&i| b_act[i * ad..(i + 1) * ad].iter().copied())
                        .collect(),
                    old_logp: chunk.iter().map(|&i| b_logp[i]).collect(),
                    old_value: chunk.iter().map(|&i| b_val[i]).collect(),
                    adv,
                    ret: chunk.iter().map(|&i| b_ret[i]).collect(),
                };
                let parts = par_loss_and_grad(
                    &self.actor,
                    &self.log_std,
                    &self.critic,
                    &batch_data,
                    &cfg,
                    &mut grad,
                );
                kl_sum += parts.kl_sum;
                clipped += parts.clipped;
                seen += mb;
                let norm = grad.iter().map(|g| g * g).sum::<f64>().sqrt();
                if norm > cfg.max_grad_norm {
                    let s = cfg.max_grad_norm / (norm + 1e-6);
                    for g in &mut grad {
                        *g *= s;
                    }
                }
                let mut params = Vec::with_capacity(grad.len());
                params.extend_from_slice(self.actor.flat());
                params.extend_from_slice(&self.log_std);
                params.extend_from_slice(self.critic.flat());
                self.adam.step(&mut params, &grad, lr, cfg.adam_eps);
                self.actor.flat_mut().copy_from_slice(&params[..na]);
                self.log_std.copy_from_slice(&params[na..na + ad]);
                self.critic.flat_mut().copy_from_slice(&params[na + ad..]);
                stats.loss = parts.total;
                stats.pg_loss = parts.pg_loss;
                stats.v_loss = parts.v_loss;
            }
            stats.approx_kl = kl_sum / seen.max(1) as f64;
            stats.clip_frac = clipped as f64 / seen.max(1) as f64;
        }
        stats.std = self.log_std.iter().map(|l| l.exp()).sum::<f64>() / ad as f64;
        stats.episode_returns = finished;
        stats
    }

    /// Episodic mode: runs `episodes_per_update` whole episodes from reset,
    /// episode k on environment k mod num_envs; segments in episode order.
    fn collect_episodes(&mut self, norm: Option<&ObsNorm>) -> Vec<Segment> {
        let (actor, critic, log_std) = (&self.actor, &self.critic, &self.log_std);
        let cfg = &self.cfg;
        let update = self.update + 1;
        let seeder = &self.seeder;
        let n_envs = self.workers.len();
        let mut segments: Vec<Segment> = self
            .workers
            .par_iter_mut()
            .map(|w| {
                let mut out = Vec::new();
                let mut p = Actor::new(actor, critic, log_std, norm);
                for k in (w.index..cfg.episodes_per_update).step_by(n_envs) {
                    let mut rng = ChaCha8Rng::seed_from_u64(mix(mix(cfg.seed ^ 0xF)
                        ^ mix(update)
                        ^ mix(k as u64 + 1)));
                    let mut s = Segment {
                        episode: k,
                        ..Segment::default()
                    };
                    w.env.reset(seeder(update, k as u64), &mut w.obs);
                    let mut ret = 0.0;
                    for t in 0..cfg.num_steps {
                        p.act(&w.obs, &mut rng, &mut s);
                        let step = w.env.step(&p.a, &mut w.obs);
                        ret += step.reward;
                        let truncated = !step.done && (step.truncated || t + 1 == cfg.num_steps);
                        let mut reward = cfg.reward_scale * step.reward;
                        if truncated {
                            // Bootstrap through the time limit (or the cut).
                            reward += cfg.gamma * p.value(&w.obs);
                        }
                        s.rewards.push(reward);
                        s.ends.push(step.done || truncated);
                        if step.done || truncated {
                            s.finished_returns.push(ret);
                            s.finished_lengths.push(t + 1);
                            s.finished_terminated.push(step.done);
                            break;
                        }
                    }
                    out.push(s);
                }
                out
            })
            .flatten()
            .collect();
        segments.sort_by_key(|s| s.episode);
        segments
    }

    /// Runs `num_steps` in every environment with the current policy.
    fn collect(&mut self, norm: Option<&ObsNorm>) -> Vec<Segment> {
        let (actor, critic, log_std) = (&self.actor, &self.critic, &self.log_std);
        let cfg = &self.cfg;
        let update = self.update;
        self.workers
            .par_iter_mut()
            .map(|w| {
                let mut rng = ChaCha8Rng::seed_from_u64(mix(mix(cfg.seed ^ 0xE)
                    ^ mix(update)
                    ^ mix(w.index as u64 + 1)));
                let mut p = Actor::new(actor, critic, log_std, norm);
                let mut s = Segment::default();
                for _ in 0..cfg.num_steps {
                    p.act(&w.obs, &mut rng, &mut s);
                    let step = w.env.step(&p.a, &mut w.obs);
                    let mut reward = cfg.reward_scale * step.reward;
                    w.ep_return += step.reward;
                    w.ep_len += 1;
                    let ended = step.done || step.truncated;
                    if step.truncated && !step.done {
                        // Bootstrap through the time limit.
                        reward += cfg.gamma * p.value(&w.obs);
                    }
                    s.rewards.push(reward);
                    s.ends.push(ended);
                    if ended {
                        s.finished_returns.push(w.ep_return);
                        s.finished_lengths.push(w.ep_len);
                        s.finished_terminated.push(step.done);
                        w.ep_return = 0.0;
                        w.ep_len = 0;
                        w.episodes += 1;
                        let seed = mix(mix(cfg.seed) ^ mix(w.index as u64 + 1) ^ mix(w.episodes));
                        w.env.reset(seed, &mut w.obs);
                    }
                }
                s.last_value = p.value(&w.obs);
                s
            })
            .collect()
    }
}

/// One minibatch of rollout data (rows in the same order everywhere).
struct Minibatch<'a> {
    /// Normalised observations, rows × obs_dim.
    obs: &'a [f64],
    /// Actions taken, rows × act_dim.
    actions: Vec<f64>,
    /// Log-probabilities under the rollout policy.
    old_logp: Vec<f64>,
    /// Values under the rollout critic.
    old_value: Vec<f64>,
    /// Advantages (already normalised if configured).
    adv: Vec<f64>,
    /// GAE returns (value targets).
    ret: Vec<f64>,
}

impl Minibatch<'_> {
    /// Rows `r` as a minibatch of their own.
    fn rows(&self, r: std::ops::Range<usize>) -> Minibatch<'_> {
        let (od, ad) = (
            self.obs.len() / self.adv.len(),
            self.actions.len() / self.adv.len(),
        );
        Minibatch {
            obs: &self.obs[r.start * od..r.end * od],
            actions: self.actions[r.start * ad..r.end * ad].to_vec(),
            old_logp: self.old_logp[r.clone()].to_vec(),
            old_value: self.old_value[r.clone()].to_vec(),
            adv: self.adv[r.clone()].to_vec(),
            ret: self.ret[r].to_vec(),
        }
    }
}

/// Rows per parallel gradient job: fixed, so the summation order (and hence
/// the result) does not depend on the number of threads.
const GRAD_CHUNK: usize = 128;

/// [`loss_and_grad`] with the minibatch split into chunks of [`GRAD_CHUNK`]
/// rows computed in parallel and summed in chunk order.
fn par_loss_and_grad(
    actor: &Mlp,
    log_std: &[f64],
    critic: &Mlp,
    b: &Minibatch,
    cfg: &PpoConfig,
    grad: &mut [f64],
) -> LossParts {
    let n = b.adv.len();
    let scale = 1.0 / n as f64;
    let starts: Vec<usize> = (0..n).step_by(GRAD_CHUNK).collect();
    let len = grad.len();
    let parts: Vec<(LossParts, Vec<f64>)> = starts
        .par_iter()
        .map(|&s| {
            let mut ws = (BatchWorkspace::new(), BatchWorkspace::new());
            let mut g = vec![0.0; len];
            let part = b.rows(s..(s + GRAD_CHUNK).min(n));
            let p = loss_and_grad_part(
                actor,
                log_std,
                critic,
                (&mut ws.0, &mut ws.1),
                &part,
                cfg,
                &mut g,
                (scale, s == 0),
            );
            (p, g)
        })
        .collect();
    grad.fill(0.0);
    let mut sum = LossParts {
        total: 0.0,
        pg_loss: 0.0,
        v_loss: 0.0,
        kl_sum: 0.0,
        clipped: 0,
    };
    for (p, g) in parts {
        sum.total += p.total;
        sum.pg_loss += p.pg_loss;
        sum.v_loss += p.v_loss;
        sum.kl_sum += p.kl_sum;
        sum.clipped += p.clipped;
        for (a, x) in grad.iter_mut().zip(&g) {
            *a += x;
        }
    }
    sum
}

/// The minibatch loss and its pieces.
struct LossParts {
    total: f64,
    pg_loss: f64,
    v_loss: f64,
    kl_sum: f64,
    clipped: usize,
}

/// PPO loss `pg − ent_coef·entropy + vf_coef·v` of a minibatch and its
/// gradient w.r.t. (actor params, log_std, critic params), concatenated in
/// that order into `grad` (overwritten).
#[cfg(test)]
fn loss_and_grad(
    actor: &Mlp,
    log_std: &[f64],
    critic: &Mlp,
    ws: (&mut BatchWorkspace, &mut BatchWorkspace),
    b: &Minibatch,
    cfg: &PpoConfig,
    grad: &mut [f64],
) -> LossParts {
    let inv = 1.0 / b.adv.len() as f64;
    loss_and_grad_part(actor, log_std, critic, ws, b, cfg, grad, (inv, true))
}

/// The rows of `b`'s share of the loss of a larger minibatch: per-row terms
/// weighted by `scale` (1 / the whole minibatch's size), the entropy term
/// only if `entropy` (in exactly one part).
#[allow(clippy::too_many_arguments)]
fn loss_and_grad_part(
    actor: &Mlp,
    log_std: &[f64],
    critic: &Mlp,
    (wa, wc): (&mut BatchWorkspace, &mut BatchWorkspace),
    b: &Minibatch,
    cfg: &PpoConfig,
    grad: &mut [f64],
    (inv, entropy_term): (f64, bool),
) -> LossParts {
    let (ad, mb) = (actor.output_dim(), b.adv.len());
    let (na, nc) = (actor.n_params(), critic.n_params());
    let mean = actor.forward_batch(wa, b.obs, mb).to_vec();
    let value = critic.forward_batch(wc, b.obs, mb).to_vec();
    let ent_coef = if entropy_term { cfg.ent_coef } else { 0.0 };
    let mut dmean = vec![0.0; mb * ad];
    // d(−ent_coef · Σ(log σ + ½ log 2πe))/d log σ = −ent_coef.
    let mut dlog_std = vec![-ent_coef; ad];
    let mut dvalue = vec![0.0; mb];
    let (mut pg_loss, mut v_loss, mut kl_sum, mut clipped) = (0.0, 0.0, 0.0, 0);
    for r in 0..mb {
        let a = &b.actions[r * ad..(r + 1) * ad];
        let mu = &mean[r * ad..(r + 1) * ad];
        let logp = gaussian_logp(a, mu, log_std);
        let (l, dl) = clipped_surrogate(logp, b.old_logp[r], b.adv[r], cfg.clip_coef);
        pg_loss += l * inv;
        let log_ratio = logp - b.old_logp[r];
        // The k3 estimator of KL(old‖new), as CleanRL logs it.
        kl_sum += log_ratio.exp() - 1.0 - log_ratio;
        if (log_ratio.exp() - 1.0).abs() > cfg.clip_coef {
            clipped += 1;
        }
        let g = dl * inv;
        for d in 0..ad {
            let s2 = (2.0 * log_std[d]).exp();
            let diff = a[d] - mu[d];
            dmean[r * ad + d] = g * diff / s2;
            dlog_std[d] += g * (diff * diff / s2 - 1.0);
        }
        let (vl, dv) = value_loss(
            value[r],
            b.old_value[r],
            b.ret[r],
            cfg.clip_coef,
            cfg.clip_vloss,
        );
        v_loss += vl * inv;
        dvalue[r] = cfg.vf_coef * dv * inv;
    }
    let entropy: f64 = log_std.iter().map(|l| l + 0.5 * (1.0 + LOG_2PI)).sum();
    let (ga, rest) = grad.split_at_mut(na);
    let (gl, gc) = rest.split_at_mut(ad);
    debug_assert_eq!(gc.len(), nc);
    actor.backward(wa, &dmean, ga, None);
    gl.copy_from_slice(&dlog_std);
    critic.backward(wc, &dvalue, gc, None);
    LossParts {
        total: pg_loss - ent_coef * entropy + cfg.vf_coef * v_loss,
        pg_loss,
        v_loss,
        kl_sum,
        clipped,
    }
}

/// log N(a; μ, diag(exp(log_std))²).
fn gaussian_logp(a: &[f64], mu: &[f64], log_std: &[f64]) -> f64 {
    let mut lp = 0.0;
    for d in 0..a.len() {
        let z = (a[d] - mu[d]) / log_std[d].exp();
        lp += -0.5 * z * z - log_std[d] - 0.5 * LOG_2PI;
    }
    lp
}

/// Value loss `½ max((v − R)², (v_clip − R)²)` (or `½ (v − R)²` unclipped),
/// with `v_clip = v_old + clip(v − v_old, ±ε)`, and its derivative w.r.t. v.
pub fn value_loss(v: f64, v_old: f64, ret: f64, clip: f64, clip_vloss: bool) -> (f64, f64) {
    let unclipped = (v - ret).powi(2);
    if !clip_vloss {
        return (0.5 * unclipped, v - ret);
    }
    let dv = v - v_old;
    let vc = v_old + dv.clamp(-clip, clip);
    let clipped = (vc - ret).powi(2);
    if unclipped >= clipped {
        (0.5 * unclipped, v - ret)
    } else {
        let inside = dv.abs() < clip;
        (0.5 * clipped, if inside { vc - ret } else { 0.0 })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rollout::run_episode;
    use crate::toy::PointTarget;

    #[test]
    fn gae_matches_hand_computation() {
        // γ = 0.9, λ = 0.5; three steps, episode ends after step 1.
        let r = [1.0, 2.0, 3.0];
        let v = [0.5, 1.0, 1.5];
        let ends = [false, true, false];
        let (adv, ret) = gae(&r, &v, &ends, 2.0, 0.9, 0.5);
        // t=2: δ = 3 + 0.9·2 − 1.5 = 3.3; A = 3.3
        // t=1: terminal: δ = 2 − 1 = 1; A = 1
        // t=0: δ = 1 + 0.9·1 − 0.5 = 1.4; A = 1.4 + 0.45·1 = 1.85
        let want = [1.85, 1.0, 3.3];
        for i in 0..3 {
            assert!((adv[i] - want[i]).abs() < 1e-12, "{adv:?}");
            assert!((ret[i] - (want[i] + v[i])).abs() < 1e-12);
        }
        // λ = 1, γ = 1, no ends: advantages are returns-to-go minus values.
        let (adv, _) = gae(&[1.0, 1.0], &[0.0, 0.0], &[false, false], 5.0, 1.0, 1.0);
        assert_eq!(adv, vec![7.0, 6.0]);
    }

    #[test]
    fn clipped_loss_matches_hand_computation() {
        let eps = 0.2;
        // r = e^{0.1} ≈ 1.105 inside the band: loss −A r, gradient −A r.
        let (l, g) = clipped_surrogate(0.1, 0.0, 2.0, eps);
        assert!((l + 2.0 * 0.1f64.exp()).abs() < 1e-12 && (g - l).abs() < 1e-12);
        // r = e^{0.5} ≈ 1.65 > 1.2 with A > 0: clipped, loss −1.2 A, no gradient.
        let (l, g) = clipped_surrogate(0.5, 0.0, 2.0, eps);
        assert!((l + 2.4).abs() < 1e-12 && g == 0.0);
        // Same ratio with A < 0: the unclipped (worse) term is kept.
        let (l, g) = clipped_surrogate(0.5, 0.0, -1.0, eps);
        assert!((l - 0.5f64.exp()).abs() < 1e-12 && (g - 0.5f64.exp()).abs() < 1e-12);
        // r = e^{−0.5} ≈ 0.61 < 0.8 with A < 0: clipped at 0.8.
        let (l, g) = clipped_surrogate(-0.5, 0.0, -1.0, eps);
        assert!((l - 0.8).abs() < 1e-12 && g == 0.0);
        // Gradient against finite differences where differentiable.
        for &(lp, a) in &[(0.05, 1.5), (-0.1, -0.7), (0.3, -2.0)] {
            let h = 1e-6;
            let num = (clipped_surrogate(lp + h, 0.0, a, eps).0
                - clipped_surrogate(lp - h, 0.0, a, eps).0)
                / (2.0 * h);
            assert!((clipped_surrogate(lp, 0.0, a, eps).1 - num).abs() < 1e-6);
        }
        // Value loss: v moved 0.5 from 1.0 toward nothing; clip 0.2.
        let (l, g) = value_loss(1.5, 1.0, 3.0, 0.2, true);
        // unclipped (1.5−3)² = 2.25, clipped (1.2−3)² = 3.24 → clipped, flat.
        assert!((l - 1.62).abs() < 1e-12 && g == 0.0);
        let (l, g) = value_loss(1.5, 1.0, 3.0, 0.2, false);
        assert!((l - 1.125).abs() < 1e-12 && (g + 1.5).abs() < 1e-12);
    }

    #[test]
    fn gaussian_logp_gradients() {
        let a = [0.3, -1.2];
        let mu = [0.1, -0.5];
        let ls = [-0.3f64, 0.4];
        let h = 1e-6;
        for d in 0..2 {
            let s2 = (2.0 * ls[d]).exp();
            let diff = a[d] - mu[d];
            let mut mp = mu;
            mp[d] += h;
            let mut mm = mu;
            mm[d] -= h;
            let num = (gaussian_logp(&a, &mp, &ls) - gaussian_logp(&a, &mm, &ls)) / (2.0 * h);
            assert!((num - diff / s2).abs() < 1e-6);
            let mut lp = ls;
            lp[d] += h;
            let mut lm = ls;
            lm[d] -= h;
            let num = (gaussian_logp(&a, &mu, &lp) - gaussian_logp(&a, &mu, &lm)) / (2.0 * h);
            assert!((num - (diff * diff / s2 - 1.0)).abs() < 1e-6);
        }
    }

    #[test]
    fn whole_loss_gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let mut actor = Mlp::new(&[3, 5, 2]);
        actor.init(1);
        let mut critic =
            Mlp::with_activations(&[3, 4, 1], &[Activation::Tanh, Activation::Linear]).unwrap();
        critic.init(2);
        for p in critic.flat_mut() {
            *p *= 3.0;
        }
        let log_std = vec![-0.2, 0.3];
        let mb = 6;
        let obs: Vec<f64> = (0..mb * 3).map(|_| rng.random_range(-1.0..1.0)).collect();
        let mut r = || rng.random_range(-1.0..1.0);
        let batch = Minibatch {
            obs: &obs,
            actions: (0..mb * 2).map(|_| r()).collect(),
            // Old log-probs near the current ones so most ratios are inside
            // the clip band and the gradient is non-trivial.
            old_logp: (0..mb).map(|_| -2.0 + 0.1 * r()).collect(),
            old_value: (0..mb).map(|_| r()).collect(),
            adv: (0..mb).map(|_| r()).collect(),
            ret: (0..mb).map(|_| 2.0 * r()).collect(),
        };
        let cfg = PpoConfig {
            ent_coef: 0.01,
            clip_coef: 10.0, // wide band: the loss is smooth around this point
            ..Default::default()
        };
        let (na, nc) = (actor.n_params(), critic.n_params());
        let mut ws = (BatchWorkspace::new(), BatchWorkspace::new());
        let mut grad = vec![0.0; na + 2 + nc];
        let loss_at = |a: &Mlp, l: &[f64], c: &Mlp| {
            let mut ws = (BatchWorkspace::new(), BatchWorkspace::new());
            let mut g = vec![0.0; na + 2 + nc];
            loss_and_grad(a, l, c, (&mut ws.0, &mut ws.1), &batch, &cfg, &mut g).total
        };
        loss_and_grad(
            &actor,
            &log_std,
            &critic,
            (&mut ws.0, &mut ws.1),
            &batch,
            &cfg,
            &mut grad,
        );
        assert!(grad.iter().any(|g| g.abs() > 1e-3));
        let h = 1e-6;
        for j in 0..na + 2 + nc {
            let (mut a, mut l, mut c) = (actor.clone(), log_std.clone(), critic.clone());
            let bump = |a: &mut Mlp, l: &mut Vec<f64>, c: &mut Mlp, dx: f64| {
                if j < na {
                    a.flat_mut()[j] += dx;
                } else if j < na + 2 {
                    l[j - na] += dx;
                } else {
                    c.flat_mut()[j - na - 2] += dx;
                }
            };
            bump(&mut a, &mut l, &mut c, h);
            let lp = loss_at(&a, &l, &c);
            bump(&mut a, &mut l, &mut c, -2.0 * h);
            let lm = loss_at(&a, &l, &c);
            let num = (lp - lm) / (2.0 * h);
            assert!(
                (grad[j] - num).abs() < 1e-6 * (1.0 + num.abs()),
                "param {j}: {} vs {num}",
                grad[j]
            );
        }
    }

    #[test]
    fn chunked_parallel_gradient_equals_the_whole_minibatch_gradient() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let mut actor = Mlp::new(&[3, 8, 2]);
        actor.init(4);
        let mut critic =
            Mlp::with_activations(&[3, 8, 1], &[Activation::Tanh, Activation::Linear]).unwrap();
        critic.init(5);
        let log_std = vec![-0.4, 0.2];
        // 300 rows: two full chunks and a partial one.
        let mb = 2 * GRAD_CHUNK + 44;
        let mut r = || rng.random_range(-1.0..1.0);
        let obs: Vec<f64> = (0..mb * 3).map(|_| r()).collect();
        let batch = Minibatch {
            obs: &obs,
            actions: (0..mb * 2).map(|_| r()).collect(),
            old_logp: (0..mb).map(|_| -2.0 + 0.3 * r()).collect(),
            old_value: (0..mb).map(|_| r()).collect(),
            adv: (0..mb).map(|_| r()).collect(),
            ret: (0..mb).map(|_| 2.0 * r()).collect(),
        };
        let cfg = PpoConfig {
            ent_coef: 0.05,
            ..Default::default()
        };
        let n = actor.n_params() + 2 + critic.n_params();
        let (mut g1, mut g2) = (vec![0.0; n], vec![7.0; n]);
        let mut ws = (BatchWorkspace::new(), BatchWorkspace::new());
        let whole = loss_and_grad(
            &actor,
            &log_std,
            &critic,
            (&mut ws.0, &mut ws.1),
            &batch,
            &cfg,
            &mut g1,
        );
        let par = par_loss_and_grad(&actor, &log_std, &critic, &batch, &cfg, &mut g2);
        assert!((whole.total - par.total).abs() < 1e-12 * (1.0 + whole.total.abs()));
        assert_eq!(whole.clipped, par.clipped);
        for (a, b) in g1.iter().zip(&g2) {
            assert!((a - b).abs() < 1e-12 * (1.0 + a.abs()), "{a} vs {b}");
        }
        assert!(g1.iter().any(|g| g.abs() > 1e-4));
    }

    fn small_cfg(seed: u64) -> PpoConfig {
        PpoConfig {
            seed,
            num_envs: 4,
            num_steps: 128,
            total_timesteps: 40 * 512,
            num_minibatches: 8,
            hidden: vec![16, 16],
            learning_rate: 3e-3,
            gamma: 0.99,
            ..Default::default()
        }
    }

    fn eval_return(ppo: &Ppo<PointTarget>) -> f64 {
        let norm = ppo.obs_norm();
        (0..20)
            .map(|s| {
                run_episode(
                    &mut PointTarget::new(50),
                    ppo.actor(),
                    norm.as_ref(),
                    10_000 + s,
                    1000,
                )
                .ret
            })
            .sum::<f64>()
            / 20.0
    }

    #[test]
    fn ppo_improves_point_to_target() {
        let mut ppo = Ppo::new(small_cfg(3), |_| PointTarget::new(50)).unwrap();
        let before = eval_return(&ppo);
        for _ in 0..40 {
            ppo.update();
        }
        let after = eval_return(&ppo);
        eprintln!("PPO on PointTarget: mean return {before:.2} → {after:.2}");
        // Doing nothing scores ≈ −30; arriving scores > 0 (the +10 bonus).
        assert!(
            after > before + 20.0 && after > 0.0,
            "return {before:.2} → {after:.2}"
        );
    }

    #[test]
    fn ppo_is_deterministic_for_any_thread_count() {
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                // Minibatches of 256 rows: two parallel gradient chunks.
                let cfg = PpoConfig {
                    num_minibatches: 2,
                    ..small_cfg(5)
                };
                let mut ppo = Ppo::new(cfg, |_| PointTarget::new(50)).unwrap();
                let s = (0..3).map(|_| ppo.update()).last().unwrap();
                (ppo.actor().flat().to_vec(), s.pg_loss.to_bits())
            })
        };
        assert_eq!(run(1), run(2));
    }
    fn episodic_cfg(seed: u64, num_envs: usize) -> PpoConfig {
        PpoConfig {
            num_envs,
            num_steps: 1000,
            episodes_per_update: 12,
            ..small_cfg(seed)
        }
    }

    #[test]
    fn episodic_ppo_improves_point_to_target() {
        let mut ppo = Ppo::new(episodic_cfg(3, 4), |_| PointTarget::new(50)).unwrap();
        let before = eval_return(&ppo);
        let mut steps = 0;
        while steps < 40 * 512 {
            let s = ppo.update();
            assert_eq!(
                s.episode_returns.len(),
                12,
                "every episode of the update ends"
            );
            assert_eq!(s.episode_lengths.iter().sum::<usize>() as u64, s.env_steps);
            steps += s.env_steps;
        }
        let after = eval_return(&ppo);
        eprintln!("episodic PPO on PointTarget: mean return {before:.2} → {after:.2}");
        assert!(
            after > before + 20.0 && after > 0.0,
            "return {before:.2} → {after:.2}"
        );
    }

    #[test]
    fn episodic_ppo_does_not_depend_on_env_count_and_resumes_exactly() {
        let run = |num_envs, updates| {
            let mut ppo = Ppo::new(episodic_cfg(9, num_envs), |_| PointTarget::new(50)).unwrap();
            let stats: Vec<UpdateStats> = (0..updates).map(|_| ppo.update()).collect();
            (ppo, stats)
        };
        let (a, sa) = run(1, 3);
        let (b, sb) = run(5, 3);
        assert_eq!(a.state(), b.state());
        assert_eq!(sa, sb);
        // Stop after two updates, go through JSON, restore into a fresh
        // learner, do the third: identical to never stopping.
        let (c, _) = run(3, 2);
        let json = serde_json::to_string(&c.state()).unwrap();
        let state: PpoState = serde_json::from_str(&json).unwrap();
        let mut d = Ppo::new(episodic_cfg(9, 2), |_| PointTarget::new(50)).unwrap();
        d.restore(&state).unwrap();
        let third = d.update();
        assert_eq!(third, sa[2]);
        assert_eq!(d.state(), a.state());
        // Without the restore the third update differs (the test can fail).
        let mut e = Ppo::new(episodic_cfg(9, 2), |_| PointTarget::new(50)).unwrap();
        assert_ne!(e.update(), sa[2]);
        // Bad state: clear error, learner unchanged.
        let mut bad = state.clone();
        bad.critic.pop();
        let before = e.state();
        let err = e.restore(&bad).unwrap_err();
        assert!(err.contains("critic"), "{err}");
        assert_eq!(e.state(), before);
        // Continuing mode refuses (its unfinished episodes are not in the state).
        let mut f = Ppo::new(small_cfg(9), |_| PointTarget::new(50)).unwrap();
        assert!(f.restore(&state).is_err());
    }
}
