//! The PPO objective: GAE, the clipped surrogate and value losses, the
//! Gaussian log-density, and the minibatch loss with its gradient (computed
//! in fixed-size chunks so the result does not depend on the thread count).

use super::PpoConfig;
use forage_policy::{BatchWorkspace, Mlp};
use rayon::prelude::*;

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

/// ln 2π, of the Gaussian log-density.
const LOG_2PI: f64 = 1.837_877_066_409_345_5;

/// One minibatch of rollout data (rows in the same order everywhere).
pub(super) struct Minibatch<'a> {
    /// Normalised observations, rows × obs_dim.
    pub(super) obs: &'a [f64],
    /// Actions taken, rows × act_dim.
    pub(super) actions: Vec<f64>,
    /// Log-probabilities under the rollout policy.
    pub(super) old_logp: Vec<f64>,
    /// Values under the rollout critic.
    pub(super) old_value: Vec<f64>,
    /// Advantages (already normalised if configured).
    pub(super) adv: Vec<f64>,
    /// GAE returns (value targets).
    pub(super) ret: Vec<f64>,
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
pub(super) const GRAD_CHUNK: usize = 128;

/// `loss_and_grad` (the tests' reference) with the minibatch split into
/// chunks of [`GRAD_CHUNK`] rows computed in parallel and summed in chunk
/// order.
pub(super) fn par_loss_and_grad(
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
pub(super) struct LossParts {
    pub(super) total: f64,
    pub(super) pg_loss: f64,
    pub(super) v_loss: f64,
    pub(super) kl_sum: f64,
    pub(super) clipped: usize,
}

/// PPO loss `pg − ent_coef·entropy + vf_coef·v` of a minibatch and its
/// gradient w.r.t. (actor params, log_std, critic params), concatenated in
/// that order into `grad` (overwritten).
#[cfg(test)]
pub(super) fn loss_and_grad(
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
pub(super) fn gaussian_logp(a: &[f64], mu: &[f64], log_std: &[f64]) -> f64 {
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
