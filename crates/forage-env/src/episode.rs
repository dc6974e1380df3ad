//! Experiments: run episodes of a driver on a scenario (in parallel,
//! deterministically) and summarise them the way the paper's tables do.
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::driver::Driver;
use crate::scenario::{Recorder, Scenario};
use crate::swarm::SafetySummary;
use crate::task::Behaviour;
use crate::task::EpisodeStats;

/// Which use a seed is for; seeds of different domains never coincide in
/// practice, so evaluation episodes are never training episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SeedDomain {
    /// CMA-ES / PPO training episodes.
    Train = 1,
    /// Evaluation episodes (`forage eval`, sweeps, the baseline).
    Eval = 2,
    /// Held-out episodes training uses to choose its best policy.
    Validation = 3,
    /// Seeds of the second and later independent training sessions.
    Session = 4,
    /// The episode after a seeded one, in an environment reset without a seed
    /// (the Python `reset()`), so one seed fixes a whole run of episodes.
    Sequel = 5,
}

/// A 64-bit seed for episode `index` of `group` (e.g. an iteration) of a run
/// with seed `run` (SplitMix64 finaliser over the mixed words).
pub fn episode_seed(domain: SeedDomain, run: u64, group: u64, index: u64) -> u64 {
    let mut z = (domain as u64)
        .wrapping_mul(0x9E37_79B9_7F4A_7C15)
        .wrapping_add(run.wrapping_mul(0xD1B5_4A32_D192_ED03))
        .wrapping_add(group.wrapping_mul(0xABC9_8388_FB8A_C5E1))
        .wrapping_add(index.wrapping_mul(0x8CB9_2BA7_2F3D_8DD7));
    for _ in 0..2 {
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
    }
    z
}

/// The seed of the episode that follows an episode of seed `seed` when the
/// environment is reset without a new seed (Gymnasium's `reset()`; the vectorised
/// env's autoreset): single and vectorised envs then agree episode by episode.
pub fn next_episode_seed(seed: u64) -> u64 {
    episode_seed(SeedDomain::Sequel, seed, 0, 0)
}

/// Evaluation seeds for `n` episodes of run seed `seed`.
pub fn eval_seeds(seed: u64, n: usize) -> Vec<u64> {
    (0..n as u64)
        .map(|i| episode_seed(SeedDomain::Eval, seed, 0, i))
        .collect()
}

/// Run one episode of scenario `env` from `seed` to its end; optionally record
/// every decision step.
pub fn run_episode<S: Scenario>(
    env: &mut S,
    driver: &mut dyn Driver<S>,
    seed: u64,
    mut trace: Option<&mut S::Trace>,
) -> S::Info {
    let mut obs = vec![0.0; env.obs_dim()];
    let mut act = vec![0.0; env.act_dim()];
    driver.attach(env);
    env.reset(seed);
    env.observe(&mut obs);
    driver.reset();
    if let Some(t) = trace.as_deref_mut() {
        t.begin(env, seed);
        t.record(env, &obs);
    }
    loop {
        driver.act(env, &obs, &mut act);
        let step = env.step(&act);
        env.observe(&mut obs);
        if let Some(t) = trace.as_deref_mut() {
            t.acted(env, &act, step.reward);
            t.record(env, &obs);
        }
        if step.done || step.truncated {
            break;
        }
    }
    env.info()
}

/// Run one episode per seed, in parallel; the result is in seed order and
/// identical for any number of threads (each episode depends only on its seed).
pub fn run_many<S, D>(template: &S, driver: &D, seeds: &[u64]) -> Vec<S::Info>
where
    S: Scenario + Clone + Send + Sync,
    S::Info: Send,
    D: Driver<S> + Clone + Send + Sync,
{
    par_seeds(template, driver, seeds, |env, d, s| {
        run_episode(env, d, s, None)
    })
}

/// [`run_many`], recording every episode: the same statistics, each with its trace.
pub fn run_many_traced<S, D>(template: &S, driver: &D, seeds: &[u64]) -> Vec<(S::Info, S::Trace)>
where
    S: Scenario + Clone + Send + Sync,
    S::Info: Send,
    S::Trace: Send,
    D: Driver<S> + Clone + Send + Sync,
{
    par_seeds(template, driver, seeds, |env, d, s| {
        let mut t = S::Trace::default();
        let st = run_episode(env, d, s, Some(&mut t));
        (st, t)
    })
}

/// `f` on a fresh clone of `template` and `driver` per seed, in parallel, in seed order.
fn par_seeds<S, D, R>(
    template: &S,
    driver: &D,
    seeds: &[u64],
    f: impl Fn(&mut S, &mut D, u64) -> R + Sync,
) -> Vec<R>
where
    S: Clone + Sync,
    D: Clone + Sync,
    R: Send,
{
    seeds
        .par_iter()
        .map(|&s| {
            let mut env = template.clone();
            let mut d = driver.clone();
            f(&mut env, &mut d, s)
        })
        .collect()
}

/// The 95 % Wilson score interval [low, high] of `k` successes in `n` trials
/// (as fractions; unlike the normal approximation it stays inside [0, 1] and
/// is not empty at 0 or n successes); `None` when `n` is 0.
pub fn wilson95(k: usize, n: usize) -> Option<[f64; 2]> {
    if n == 0 {
        return None;
    }
    let z = 1.959_963_984_540_054_f64;
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * n)) / (1.0 + z2 / n);
    let half = z / (1.0 + z2 / n) * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt();
    // At 0 and n successes the bound is exactly 0 or 1; rounding would miss it.
    let lo = if k == 0.0 { 0.0 } else { centre - half };
    let hi = if k == n { 1.0 } else { centre + half };
    Some([lo.max(0.0), hi.min(1.0)])
}

/// `k` of `n` as a percentage with its 95 % Wilson interval, e.g.
/// "86 % (78–92)" (`digits` decimals on all three; "—" with no trials).
pub fn rate_with_ci(k: usize, n: usize, digits: usize) -> String {
    match wilson95(k, n) {
        Some([lo, hi]) => format!(
            "{:.digits$} % ({:.digits$}–{:.digits$})",
            100.0 * k as f64 / n as f64,
            100.0 * lo,
            100.0 * hi
        ),
        None => "—".into(),
    }
}

/// The paper's per-setting figures. In JSON a figure that does not exist is
/// null, not 0 (the failure distance when nothing failed, its spread with one
/// failure, the steps of a win when nothing succeeded); reading null gives 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(into = "SummaryJson", from = "SummaryJson")]
pub struct Summary {
    /// Episodes run.
    pub episodes: usize,
    /// Episodes in which every box reached the nest.
    pub successes: usize,
    /// successes / episodes (0–1).
    pub success_rate: f64,
    /// Its 95 % Wilson score interval [low, high] (0–1); null with no episodes.
    #[serde(default)]
    pub success_ci95: Option<[f64; 2]>,
    /// Mean final box–goal distance of the failed episodes (cm); 0 if none failed.
    pub fail_distance_mean_cm: f64,
    /// Its sample standard deviation (cm, n − 1); 0 with fewer than two failures.
    pub fail_distance_std_cm: f64,
    /// Coefficient of variation std/mean × 100; 0 if the mean is 0.
    pub cv: f64,
    /// Mean macro steps of the successful episodes; 0 if none succeeded.
    pub mean_success_steps: f64,
    /// Mean undiscounted return.
    pub mean_return: f64,
    /// Fraction of the episodes in which the swarm reached the (first) box.
    #[serde(default)]
    pub reached_box_rate: f64,
    /// How the macro steps of all episodes fell into the cases of equation (7).
    #[serde(default)]
    pub reward_cases: CaseShares,
    /// What the formation did (shares of the episodes' summed counts).
    #[serde(default)]
    pub behaviour: BehaviourShares,
    /// Contacts and speeds near obstacles, per episode and at worst.
    #[serde(default)]
    pub safety: SafetySummary,
}

/// [`Behaviour`] summed over episodes, as shares; null where the denominator is 0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct BehaviourShares {
    /// Macro steps with an output at its clip limit, of all macro steps.
    pub clipped: f64,
    /// Macro steps with the box inside the U, of all macro steps.
    pub box_in_u: f64,
    /// Macro steps with the box inside the U and moving toward the nest.
    pub in_u_homeward: f64,
    /// Approach moves whose +1 the potential withheld, of all approach moves.
    pub withheld: Option<f64>,
    /// Mean first-touch angle (degrees; 180 = from the side away from the nest).
    pub first_touch_mean_deg: Option<f64>,
    /// Episodes whose first touch came from the far half (> 90°), of those that touched.
    pub first_touch_far: Option<f64>,
}

impl BehaviourShares {
    /// Shares of the summed [`Behaviour`] counts of these episodes.
    pub fn of(stats: &[EpisodeStats]) -> BehaviourShares {
        let steps = stats.iter().map(|s| s.steps).sum::<usize>();
        let sum = |f: fn(&Behaviour) -> usize| stats.iter().map(|s| f(&s.behaviour)).sum::<usize>();
        let share = |k: usize, n: usize| (n > 0).then(|| k as f64 / n as f64);
        let touches: Vec<f64> = stats
            .iter()
            .filter_map(|s| s.behaviour.first_touch_deg)
            .collect();
        BehaviourShares {
            clipped: share(sum(|b| b.clipped_steps), steps).unwrap_or(0.0),
            box_in_u: share(sum(|b| b.in_u_steps), steps).unwrap_or(0.0),
            in_u_homeward: share(sum(|b| b.in_u_homeward_steps), steps).unwrap_or(0.0),
            withheld: share(sum(|b| b.withheld_steps), sum(|b| b.approach_moves)),
            first_touch_mean_deg: (!touches.is_empty())
                .then(|| touches.iter().sum::<f64>() / touches.len() as f64),
            first_touch_far: share(touches.iter().filter(|&&d| d > 90.0).count(), touches.len()),
        }
    }
}

/// [`Summary`] as JSON holds it: the figures that may not exist as options.
#[derive(Serialize, Deserialize)]
struct SummaryJson {
    episodes: usize,
    successes: usize,
    success_rate: f64,
    #[serde(default)]
    success_ci95: Option<[f64; 2]>,
    fail_distance_mean_cm: Option<f64>,
    fail_distance_std_cm: Option<f64>,
    cv: Option<f64>,
    mean_success_steps: Option<f64>,
    mean_return: f64,
    #[serde(default)]
    reached_box_rate: f64,
    #[serde(default)]
    reward_cases: CaseShares,
    #[serde(default)]
    behaviour: BehaviourShares,
    #[serde(default)]
    safety: SafetySummary,
}

impl From<Summary> for SummaryJson {
    fn from(s: Summary) -> SummaryJson {
        SummaryJson {
            episodes: s.episodes,
            successes: s.successes,
            success_rate: s.success_rate,
            success_ci95: s.success_ci95,
            fail_distance_mean_cm: s.fail_mean_cm(),
            fail_distance_std_cm: s.fail_std_cm(),
            cv: s.fail_cv(),
            mean_success_steps: s.success_steps(),
            mean_return: s.mean_return,
            reached_box_rate: s.reached_box_rate,
            reward_cases: s.reward_cases,
            behaviour: s.behaviour,
            safety: s.safety,
        }
    }
}

impl From<SummaryJson> for Summary {
    fn from(j: SummaryJson) -> Summary {
        Summary {
            episodes: j.episodes,
            successes: j.successes,
            success_rate: j.success_rate,
            success_ci95: j.success_ci95,
            fail_distance_mean_cm: j.fail_distance_mean_cm.unwrap_or(0.0),
            fail_distance_std_cm: j.fail_distance_std_cm.unwrap_or(0.0),
            cv: j.cv.unwrap_or(0.0),
            mean_success_steps: j.mean_success_steps.unwrap_or(0.0),
            mean_return: j.mean_return,
            reached_box_rate: j.reached_box_rate,
            reward_cases: j.reward_cases,
            behaviour: j.behaviour,
            safety: j.safety,
        }
    }
}

/// Fractions of macro steps per case of equation (7) (they sum to 1).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct CaseShares {
    /// +100: the box reached the goal.
    pub goal: f64,
    /// +1: approaching the box.
    pub approach: f64,
    /// +5: at the box, the box closer to the goal.
    pub push: f64,
    /// −1: anything else.
    pub other: f64,
}

impl CaseShares {
    /// Shares of the summed `case_steps` of these episodes (all 0 if none).
    pub fn of(stats: &[EpisodeStats]) -> CaseShares {
        let mut n = [0usize; 4];
        for s in stats {
            for (a, b) in n.iter_mut().zip(s.case_steps) {
                *a += b;
            }
        }
        let total = n.iter().sum::<usize>().max(1) as f64;
        CaseShares {
            goal: n[0] as f64 / total,
            approach: n[1] as f64 / total,
            push: n[2] as f64 / total,
            other: n[3] as f64 / total,
        }
    }
}

impl Summary {
    /// The failed episodes' mean box–goal distance (cm); `None` if none failed.
    pub fn fail_mean_cm(&self) -> Option<f64> {
        (self.successes < self.episodes).then_some(self.fail_distance_mean_cm)
    }

    /// Its standard deviation (cm); `None` with fewer than two failures.
    pub fn fail_std_cm(&self) -> Option<f64> {
        (self.episodes - self.successes > 1).then_some(self.fail_distance_std_cm)
    }

    /// Its coefficient of variation; `None` with fewer than two failures.
    pub fn fail_cv(&self) -> Option<f64> {
        (self.episodes - self.successes > 1).then_some(self.cv)
    }

    /// The mean macro steps of a success; `None` if none succeeded.
    pub fn success_steps(&self) -> Option<f64> {
        (self.successes > 0).then_some(self.mean_success_steps)
    }

    /// The success rate with its 95 % interval, e.g. "86 % (78–92)"; `digits`
    /// decimals on all three.
    pub fn success_with_ci(&self, digits: usize) -> String {
        rate_with_ci(self.successes, self.episodes, digits)
    }

    /// Summarise episodes (sums taken in order, so the figures are deterministic).
    pub fn of(stats: &[EpisodeStats]) -> Summary {
        let episodes = stats.len();
        let successes = stats.iter().filter(|s| s.success).count();
        let fails: Vec<f64> = stats
            .iter()
            .filter(|s| !s.success)
            .map(|s| s.final_distance * 100.0)
            .collect();
        let mean = |v: &[f64]| {
            if v.is_empty() {
                0.0
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let fm = mean(&fails);
        let fs = if fails.len() > 1 {
            (fails.iter().map(|x| (x - fm).powi(2)).sum::<f64>() / (fails.len() - 1) as f64).sqrt()
        } else {
            0.0
        };
        let steps: Vec<f64> = stats
            .iter()
            .filter(|s| s.success)
            .map(|s| s.steps as f64)
            .collect();
        let rets: Vec<f64> = stats.iter().map(|s| s.ret).collect();
        Summary {
            episodes,
            successes,
            success_rate: if episodes > 0 {
                successes as f64 / episodes as f64
            } else {
                0.0
            },
            success_ci95: wilson95(successes, episodes),
            fail_distance_mean_cm: fm,
            fail_distance_std_cm: fs,
            cv: if fm > 0.0 { fs / fm * 100.0 } else { 0.0 },
            mean_success_steps: mean(&steps),
            mean_return: mean(&rets),
            reached_box_rate: if episodes > 0 {
                stats.iter().filter(|s| s.reached_box.is_some()).count() as f64 / episodes as f64
            } else {
                0.0
            },
            reward_cases: CaseShares::of(stats),
            behaviour: BehaviourShares::of(stats),
            safety: SafetySummary::of(stats.iter().map(|s| &s.safety)),
        }
    }
}

/// The header of [`episodes_csv`].
pub const EPISODES_CSV_HEADER: &str = "episode,seed,success,delivered,steps,final_distance_cm,return,reached_box_step,approach_steps,push_steps,other_steps,clipped_steps,in_u_steps,in_u_homeward_steps,approach_moves,withheld_steps,first_touch_deg,robot_contacts,robot_contact_s,wall_contacts,wall_contact_s,min_wall_gap_m,peak_speed_near_mps";

/// One row of the per-episode CSV (`forage eval --episodes-csv`).
#[derive(Serialize)]
struct EpisodeRow {
    episode: usize,
    seed: u64,
    success: bool,
    delivered: usize,
    steps: usize,
    #[serde(serialize_with = "crate::csv_fields::display")]
    final_distance_cm: f64,
    #[serde(rename = "return", serialize_with = "crate::csv_fields::display")]
    ret: f64,
    reached_box_step: Option<usize>,
    approach_steps: usize,
    push_steps: usize,
    other_steps: usize,
    clipped_steps: usize,
    in_u_steps: usize,
    in_u_homeward_steps: usize,
    approach_moves: usize,
    withheld_steps: usize,
    #[serde(serialize_with = "crate::csv_fields::display_opt")]
    first_touch_deg: Option<f64>,
    robot_contacts: usize,
    #[serde(serialize_with = "crate::csv_fields::display")]
    robot_contact_s: f64,
    wall_contacts: usize,
    #[serde(serialize_with = "crate::csv_fields::display")]
    wall_contact_s: f64,
    #[serde(serialize_with = "crate::csv_fields::display_opt")]
    min_wall_gap_m: Option<f64>,
    #[serde(serialize_with = "crate::csv_fields::display")]
    peak_speed_near_mps: f64,
}

/// One CSV row per episode (in the given order), for looking at failures one by one.
pub fn episodes_csv(stats: &[EpisodeStats]) -> String {
    let rows: Vec<EpisodeRow> = stats
        .iter()
        .enumerate()
        .map(|(i, e)| EpisodeRow {
            episode: i,
            seed: e.seed,
            success: e.success,
            delivered: e.delivered,
            steps: e.steps,
            final_distance_cm: e.final_distance * 100.0,
            ret: e.ret,
            reached_box_step: e.reached_box,
            approach_steps: e.case_steps[1],
            push_steps: e.case_steps[2],
            other_steps: e.case_steps[3],
            clipped_steps: e.behaviour.clipped_steps,
            in_u_steps: e.behaviour.in_u_steps,
            in_u_homeward_steps: e.behaviour.in_u_homeward_steps,
            approach_moves: e.behaviour.approach_moves,
            withheld_steps: e.behaviour.withheld_steps,
            first_touch_deg: e.behaviour.first_touch_deg,
            robot_contacts: e.safety.robot_contacts,
            robot_contact_s: e.safety.robot_contact_s,
            wall_contacts: e.safety.wall_contacts,
            wall_contact_s: e.safety.wall_contact_s,
            min_wall_gap_m: e.safety.min_wall_gap_m,
            peak_speed_near_mps: e.safety.peak_speed_near_mps,
        })
        .collect();
    crate::csv_fields::to_csv(&rows)
}

mod trace;
pub use trace::{fixed_columns as trace_fixed_columns, FormationShot, StepShot, Trace};

#[cfg(test)]
mod tests;
