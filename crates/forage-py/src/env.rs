//! The formation-level MDP (the paper's, as `forage eval` runs it) for one env
//! and for N envs stepped in parallel with the GIL released.
use forage_draw::episode::scene_at;
use forage_draw::scene::{render_rgb, SceneOptions};
use forage_env::episode::{next_episode_seed, Trace};
use forage_env::task::foraging::{ACT_DIM, OBS_DIM};
use forage_env::task::{EpisodeStats, Foraging};
use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArrayDyn, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use rayon::prelude::*;

use crate::err;
use crate::scenario::Scenario;

/// Most envs in one `VecEnv`: each is a whole world, so a mistaken count raises
/// rather than exhausting memory.
const MAX_ENVS: usize = 1 << 16;

/// Most worker threads of a `VecEnv`'s pool (more only cost memory and switches).
const MAX_THREADS: usize = 1024;

/// One environment and the seed its next unseeded reset uses.
#[derive(Clone)]
pub(crate) struct Slot {
    env: Foraging,
    next_seed: Option<u64>,
    ended: bool,
}

/// What one macro step reported.
#[derive(Clone, Copy, Default)]
pub(crate) struct Out {
    reward: f64,
    terminated: bool,
    truncated: bool,
    case: i8,
}

impl Slot {
    fn new(template: &Foraging) -> Slot {
        Slot {
            env: template.clone(),
            next_seed: None,
            ended: false,
        }
    }

    /// Start an episode from `seed`, or from the seed that follows the last one.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f64]) -> Result<u64, String> {
        let s = seed
            .or(self.next_seed)
            .ok_or("reset without a seed before any seeded reset: pass seed= the first time")?;
        self.env.reset_episode(s);
        self.env.observe(obs);
        self.next_seed = Some(next_episode_seed(s));
        self.ended = false;
        Ok(s)
    }

    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Out {
        let (reward, terminated, truncated) = self.env.step_action(a);
        self.env.observe(obs);
        self.ended = terminated || truncated;
        Out {
            reward,
            terminated,
            truncated,
            case: self.env.last_case().map_or(-1, |c| c.index() as i8),
        }
    }
}

/// Refuse a non-finite action entry (the Rust side would silently read it as 0).
fn check_finite(a: &[f64], width: usize) -> Result<(), String> {
    match a.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(k) if width == a.len() => Err(format!(
            "action[{k}] = {}: expected a finite number in [-1, 1] (finite values outside are clipped)",
            a[k]
        )),
        Some(k) => Err(format!(
            "actions[{}][{}] = {}: expected a finite number in [-1, 1] (finite values outside are clipped)",
            k / width,
            k % width,
            a[k]
        )),
    }
}

/// The episode statistics as a dict with the columns of `forage eval --episodes-csv`.
pub(crate) fn stats_dict<'py>(py: Python<'py>, s: &EpisodeStats) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("seed", s.seed)?;
    d.set_item("success", s.success)?;
    d.set_item("delivered", s.delivered)?;
    d.set_item("steps", s.steps)?;
    d.set_item("final_distance_cm", s.final_distance * 100.0)?;
    d.set_item("return", s.ret)?;
    d.set_item("reached_box_step", s.reached_box)?;
    d.set_item("goal_steps", s.case_steps[0])?;
    d.set_item("approach_steps", s.case_steps[1])?;
    d.set_item("push_steps", s.case_steps[2])?;
    d.set_item("other_steps", s.case_steps[3])?;
    let b = &s.behaviour;
    d.set_item("clipped_steps", b.clipped_steps)?;
    d.set_item("in_u_steps", b.in_u_steps)?;
    d.set_item("in_u_homeward_steps", b.in_u_homeward_steps)?;
    d.set_item("approach_moves", b.approach_moves)?;
    d.set_item("withheld_steps", b.withheld_steps)?;
    // NaN, not None, where the swarm never reached the box: vector envs stack
    // these into float arrays.
    d.set_item("first_touch_deg", b.first_touch_deg.unwrap_or(f64::NAN))?;
    let z = &s.safety;
    d.set_item("robot_contacts", z.robot_contacts)?;
    d.set_item("robot_contact_s", z.robot_contact_s)?;
    d.set_item("wall_contacts", z.wall_contacts)?;
    d.set_item("wall_contact_s", z.wall_contact_s)?;
    d.set_item("min_wall_gap_m", z.min_wall_gap_m.unwrap_or(f64::NAN))?;
    d.set_item("peak_speed_near_mps", z.peak_speed_near_mps)?;
    Ok(d)
}

/// The world's state: robots, boxes and formation (for tests and users' plots).
pub(crate) fn state_dict<'py>(py: Python<'py>, env: &Foraging) -> PyResult<Bound<'py, PyDict>> {
    let snap = env.world.snapshot();
    let d = PyDict::new(py);
    let robots: Vec<(f64, f64, f64)> = snap.robots.iter().map(|r| (r.x, r.y, r.theta)).collect();
    let boxes: Vec<(f64, f64, f64)> = snap.boxes.iter().map(|b| (b.x, b.y, b.theta)).collect();
    let f = &env.swarm.formation;
    d.set_item("robots", robots)?;
    d.set_item("boxes", boxes)?;
    d.set_item("formation", (f.pose.x, f.pose.y, f.pose.theta, f.radius))?;
    d.set_item("time", snap.time)?;
    d.set_item("steps", env.steps())?;
    Ok(d)
}

/// An RGB frame (height, width, 3) of the trace's last instant, as `forage render` draws it.
pub(crate) fn frame<'py>(
    py: Python<'py>,
    trace: &Trace,
    width: u32,
    label: Option<String>,
) -> PyResult<Bound<'py, PyArray3<u8>>> {
    if trace.worlds.is_empty() {
        return Err(err("render before reset: nothing to draw yet"));
    }
    let scene = scene_at(trace, trace.worlds.len() - 1, label);
    let img =
        render_rgb(&scene, width, &SceneOptions::default()).map_err(|e| err(format!("{e:#}")))?;
    let flat = PyArray1::from_vec(py, img.data);
    flat.reshape([img.height as usize, img.width as usize, 3])
}

/// One foraging environment (the Rust half of `forage.ForagingEnv`).
#[pyclass(module = "forage._forage")]
pub struct Env {
    slot: Slot,
    trace: Option<Trace>,
}

#[pymethods]
impl Env {
    /// A fresh env of `scenario`; `record` keeps every macro step for `render`.
    #[new]
    #[pyo3(signature = (scenario, record=false))]
    fn new(scenario: &Scenario, record: bool) -> Env {
        Env {
            slot: Slot::new(&scenario.template),
            trace: record.then(Trace::default),
        }
    }

    /// Start an episode; returns (observation, episode seed used).
    #[pyo3(signature = (seed=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seed: Option<u64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, u64)> {
        let mut obs = [0.0; OBS_DIM];
        let s = self.slot.reset(seed, &mut obs).map_err(err)?;
        if let Some(t) = &mut self.trace {
            t.begin(&self.slot.env, s);
            t.record(&self.slot.env, &obs);
        }
        Ok((PyArray1::from_slice(py, &obs), s))
    }

    /// One macro step; returns (observation, reward, terminated, truncated, reward case).
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: PyReadonlyArrayDyn<'py, f64>,
    ) -> PyResult<(Bound<'py, PyArray1<f64>>, f64, bool, bool, i8)> {
        if action.shape() != [ACT_DIM] {
            return Err(err(format!(
                "action has shape {:?}: expected ({ACT_DIM},) = (v_tras, v_rot, v_sca)",
                action.shape()
            )));
        }
        let a = action.as_slice().map_err(err)?;
        check_finite(a, ACT_DIM).map_err(err)?;
        if self.slot.next_seed.is_none() {
            return Err(err("step before reset: call reset(seed=...) first"));
        }
        if self.slot.ended {
            return Err(err(
                "step after the episode ended (terminated or truncated): call reset() first",
            ));
        }
        let mut obs = [0.0; OBS_DIM];
        let o = self.slot.step(a, &mut obs);
        if let Some(t) = &mut self.trace {
            t.acted(a, o.reward, self.slot.env.last_case());
            t.record(&self.slot.env, &obs);
        }
        Ok((
            PyArray1::from_slice(py, &obs),
            o.reward,
            o.terminated,
            o.truncated,
            o.case,
        ))
    }

    /// The statistics of the episode so far (the `forage eval --episodes-csv` columns).
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        stats_dict(py, &self.slot.env.stats())
    }

    /// Robots, boxes and formation as they are now.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        state_dict(py, &self.slot.env)
    }

    /// The current frame as an RGB array (height, width, 3), paths included.
    #[pyo3(signature = (width=500, label=None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        label: Option<String>,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let t = self
            .trace
            .as_ref()
            .ok_or_else(|| err("this env was made without render_mode=\"rgb_array\""))?;
        frame(py, t, width, label)
    }
}

/// How a vector env restarts its finished episodes (Gymnasium 1.x's `AutoresetMode`).
#[derive(Clone, Copy, PartialEq, Eq)]
enum Autoreset {
    /// The step after an episode ends resets it (reward 0, action ignored).
    NextStep,
    /// The ending step resets it and reports the final observation separately.
    SameStep,
    /// Never; the caller resets finished envs with a mask.
    Disabled,
}

/// N foraging environments stepped in parallel (the Rust half of `forage.vector.ForagingVectorEnv`).
#[pyclass(module = "forage._forage")]
pub struct VecEnv {
    slots: Vec<Slot>,
    mode: Autoreset,
    pool: rayon::ThreadPool,
    started: bool,
}

/// Borrow a C-contiguous float64/bool/int8 array of exactly `shape` for writing.
macro_rules! out_slice {
    ($arr:expr, $shape:expr, $name:expr) => {{
        if $arr.shape() != $shape {
            return Err(err(format!(
                "{} has shape {:?}: expected {:?}",
                $name,
                $arr.shape(),
                $shape
            )));
        }
        $arr.as_slice_mut()
            .map_err(|e| err(format!("{}: {e}", $name)))?
    }};
}

#[pymethods]
impl VecEnv {
    /// `n` envs of `scenario`; `autoreset` is "next_step", "same_step" or "disabled";
    /// `threads` worker threads (0 = one per core; results never depend on it).
    #[new]
    #[pyo3(signature = (scenario, n, autoreset="next_step", threads=0))]
    fn new(scenario: &Scenario, n: usize, autoreset: &str, threads: usize) -> PyResult<VecEnv> {
        if !(1..=MAX_ENVS).contains(&n) {
            return Err(err(format!(
                "num_envs = {n}: expected 1 to {MAX_ENVS} environments"
            )));
        }
        if threads > MAX_THREADS {
            return Err(err(format!(
                "threads = {threads}: expected 0 (one per core) to {MAX_THREADS}"
            )));
        }
        let mode = match autoreset {
            "next_step" => Autoreset::NextStep,
            "same_step" => Autoreset::SameStep,
            "disabled" => Autoreset::Disabled,
            other => {
                return Err(err(format!(
                    "autoreset = {other:?}: expected \"next_step\", \"same_step\" or \"disabled\""
                )))
            }
        };
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(err)?;
        Ok(VecEnv {
            slots: vec![Slot::new(&scenario.template); n],
            mode,
            pool,
            started: false,
        })
    }

    /// Number of envs.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Reset the envs where `mask` is true (all if None) from `seeds` (None entries:
    /// the seed after each env's last episode), writing observations into `obs` (n, 6).
    #[pyo3(signature = (seeds, obs, mask=None))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        seeds: Vec<Option<u64>>,
        mut obs: numpy::PyReadwriteArray2<'py, f64>,
        mask: Option<Vec<bool>>,
    ) -> PyResult<Vec<u64>> {
        let n = self.slots.len();
        if seeds.len() != n {
            return Err(err(format!("{} seeds for {n} envs", seeds.len())));
        }
        let mask = mask.unwrap_or_else(|| vec![true; n]);
        if mask.len() != n {
            return Err(err(format!(
                "reset_mask has {} entries for {n} envs",
                mask.len()
            )));
        }
        let obs = out_slice!(obs, [n, OBS_DIM], "obs");
        let slots = &mut self.slots;
        let pool = &self.pool;
        let used: Result<Vec<u64>, String> = py.detach(|| {
            pool.install(|| {
                slots
                    .par_iter_mut()
                    .zip(obs.par_chunks_mut(OBS_DIM))
                    .zip(seeds.par_iter().zip(mask.par_iter()))
                    .enumerate()
                    .map(|(i, ((slot, o), (&seed, &m)))| {
                        if m {
                            slot.reset(seed, o).map_err(|e| format!("env {i}: {e}"))
                        } else {
                            Ok(0)
                        }
                    })
                    .collect()
            })
        });
        self.started = true;
        used.map_err(err)
    }

    /// One macro step of every env under `actions` (n, 3), writing into `obs` (n, 6),
    /// `rewards`, `terminated`, `truncated` (n,) and `cases` (n,) int8 (-1 = no step);
    /// under same_step also `final_obs` (n, 6). Returns (index, statistics) of every
    /// episode that ended in this step.
    #[pyo3(signature = (actions, obs, rewards, terminated, truncated, cases, final_obs=None))]
    #[allow(clippy::too_many_arguments)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArrayDyn<'py, f64>,
        mut obs: numpy::PyReadwriteArray2<'py, f64>,
        mut rewards: numpy::PyReadwriteArray1<'py, f64>,
        mut terminated: numpy::PyReadwriteArray1<'py, bool>,
        mut truncated: numpy::PyReadwriteArray1<'py, bool>,
        mut cases: numpy::PyReadwriteArray1<'py, i8>,
        mut final_obs: Option<numpy::PyReadwriteArray2<'py, f64>>,
    ) -> PyResult<Vec<(usize, Bound<'py, PyDict>)>> {
        let n = self.slots.len();
        if actions.shape() != [n, ACT_DIM] {
            return Err(err(format!(
                "actions have shape {:?}: expected ({n}, {ACT_DIM})",
                actions.shape()
            )));
        }
        let acts = actions.as_slice().map_err(err)?;
        check_finite(acts, ACT_DIM).map_err(err)?;
        if !self.started {
            return Err(err("step before reset: call reset(seed=...) first"));
        }
        if self.mode == Autoreset::Disabled {
            if let Some(i) = self.slots.iter().position(|s| s.ended) {
                return Err(err(format!("env {i} has ended and autoreset is disabled: reset it first (reset(options={{\"reset_mask\": mask}}))")));
            }
        }
        let obs = out_slice!(obs, [n, OBS_DIM], "obs");
        let rewards = out_slice!(rewards, [n], "rewards");
        let terminated = out_slice!(terminated, [n], "terminated");
        let truncated = out_slice!(truncated, [n], "truncated");
        let cases = out_slice!(cases, [n], "cases");
        let final_buf = match (&mut final_obs, self.mode) {
            (Some(f), Autoreset::SameStep) => Some(out_slice!(f, [n, OBS_DIM], "final_obs")),
            (None, Autoreset::SameStep) => return Err(err("same_step needs final_obs")),
            _ => None,
        };
        let mode = self.mode;
        let slots = &mut self.slots;
        let pool = &self.pool;
        let ended: Vec<Option<EpisodeStats>> = py.detach(|| {
            let finals: Vec<Option<&mut [f64]>> = match final_buf {
                Some(f) => f.chunks_mut(OBS_DIM).map(Some).collect(),
                None => (0..n).map(|_| None).collect(),
            };
            pool.install(|| {
                slots
                    .par_iter_mut()
                    .zip(acts.par_chunks(ACT_DIM))
                    .zip(obs.par_chunks_mut(OBS_DIM))
                    .zip(finals)
                    .map(|(((slot, a), o), fin)| {
                        if mode == Autoreset::NextStep && slot.ended {
                            // The reset cannot fail: the slot has run an episode.
                            let _ = slot.reset(None, o);
                            return (Out::default(), None);
                        }
                        let out = slot.step(a, o);
                        let stats = slot.ended.then(|| slot.env.stats());
                        if mode == Autoreset::SameStep && slot.ended {
                            if let Some(f) = fin {
                                f.copy_from_slice(o);
                            }
                            let _ = slot.reset(None, o);
                        }
                        (out, stats)
                    })
                    .collect::<Vec<_>>()
            })
            .into_iter()
            .enumerate()
            .map(|(i, (out, stats))| {
                rewards[i] = out.reward;
                terminated[i] = out.terminated;
                truncated[i] = out.truncated;
                cases[i] = out.case;
                stats
            })
            .collect()
        });
        ended
            .iter()
            .enumerate()
            .filter_map(|(i, s)| s.as_ref().map(|s| (i, s)))
            .map(|(i, s)| Ok((i, stats_dict(py, s)?)))
            .collect()
    }

    /// Robots, boxes and formation of env `i`.
    fn state<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyDict>> {
        let s = self
            .slots
            .get(i)
            .ok_or_else(|| err(format!("env {i}: there are {} envs", self.slots.len())))?;
        state_dict(py, &s.env)
    }
}
