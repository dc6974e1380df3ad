//! What an episode looked like, macro step by macro step, and its CSV file
//! (`forage eval --trace DIR`; the columns are documented in docs/TRACE.md).
use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::csv_fields::{table_to_csv, Cell};
use crate::error::EnvError;
use crate::scenario::Recorder;
use crate::sim::{BoxShot, Pose, RobotShot, Snapshot};
use crate::swarm::Safety;
use crate::task::foraging::{Foraging, RewardCase, ACT_DIM, OBS_DIM, TERMS};

/// The formation at one macro step, for pictures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FormationShot {
    /// Formation pose.
    pub pose: Pose,
    /// Radius C.
    pub radius: f64,
    /// Opening α.
    pub alpha: f64,
    /// Slot positions.
    pub slots: Vec<(f64, f64)>,
    /// `slot_of[i]`: the slot robot i chases.
    #[serde(default)]
    pub slot_of: Vec<usize>,
}

/// What the driver saw, did and earned at one instant of an episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StepShot {
    /// The observation the driver was given at this instant.
    pub obs: [f64; OBS_DIM],
    /// The action it took on it (none at the last instant).
    pub action: Option<[f64; ACT_DIM]>,
    /// The reward that action earned over the next macro step.
    pub reward: Option<f64>,
    /// Its case of equation (7).
    pub case: Option<RewardCase>,
    /// Every robot's commanded wheel speeds (left, right; m/s) at this instant.
    pub wheels: Vec<(f64, f64)>,
    /// Every robot's last LiDAR scan (m per beam; empty at the first instant,
    /// before any robot has scanned).
    pub lidar: Vec<Vec<f64>>,
    /// The episode's safety measures up to this instant.
    #[serde(default)]
    pub safety: Safety,
}

/// What an episode looked like, one entry per macro step (plus the start).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trace {
    /// Episode seed.
    #[serde(default)]
    pub seed: u64,
    /// World snapshots.
    pub worlds: Vec<Snapshot>,
    /// Formation at the same instants.
    pub formations: Vec<FormationShot>,
    /// Observation, action, reward, wheels and scans at the same instants.
    #[serde(default)]
    pub steps: Vec<StepShot>,
    /// LiDAR beam directions relative to the heading (rad, CCW).
    #[serde(default)]
    pub beam_angles: Vec<f64>,
    /// The nest: centre x, y and radius (m); the scenario's, not the world's.
    #[serde(default)]
    pub nest: (f64, f64, f64),
    /// The robots followed no formation (the end-to-end layer or the
    /// occlusion rule's slots): pictures leave the U out. Not in the CSV (a trace read back draws it).
    #[serde(default)]
    pub end_to_end: bool,
}

impl Trace {
    /// Start recording an episode of `env` (already reset) with this seed.
    pub fn begin(&mut self, env: &Foraging, seed: u64) {
        let n = &env.task.nest;
        *self = Trace {
            seed,
            beam_angles: env.world.beam_angles().to_vec(),
            nest: (n.x, n.y, n.radius),
            end_to_end: !env.swarm_cfg.follows_formation(),
            ..Trace::default()
        };
    }

    /// Record the instant after reset or after a macro step; `obs` is what the
    /// driver is given next.
    pub fn record(&mut self, env: &Foraging, obs: &[f64]) {
        let f = &env.swarm.formation;
        let first = self.worlds.is_empty();
        self.worlds.push(env.world.snapshot());
        self.formations.push(FormationShot {
            pose: f.pose,
            radius: f.radius,
            alpha: f.alpha,
            slots: f.slots(),
            slot_of: f.slot_of.clone(),
        });
        let robots = &env.swarm.robots;
        let mut o = [0.0; OBS_DIM];
        o.copy_from_slice(&obs[..OBS_DIM]);
        self.steps.push(StepShot {
            obs: o,
            action: None,
            reward: None,
            case: None,
            wheels: robots.iter().map(|&r| env.world.wheel_speeds(r)).collect(),
            lidar: if first {
                Vec::new()
            } else {
                (0..robots.len())
                    .map(|i| env.swarm.last_scan(i).to_vec())
                    .collect()
            },
            safety: env.swarm.safety(),
        });
    }

    /// Attach the action taken at the last recorded instant and what it earned.
    pub fn acted(&mut self, action: &[f64], reward: f64, case: Option<RewardCase>) {
        if let Some(s) = self.steps.last_mut() {
            let mut a = [0.0; ACT_DIM];
            a.copy_from_slice(&action[..ACT_DIM]);
            s.action = Some(a);
            s.reward = Some(reward);
            s.case = case;
        }
    }

    /// Per-robot paths (x, y) over the episode.
    pub fn trails(&self) -> Vec<Vec<(f64, f64)>> {
        let n = self.worlds.first().map_or(0, |w| w.robots.len());
        (0..n)
            .map(|i| {
                self.worlds
                    .iter()
                    .map(|w| (w.robots[i].x, w.robots[i].y))
                    .collect()
            })
            .collect()
    }

    /// The column names of [`Trace::to_csv`] for this trace's robots, boxes and beams.
    pub fn csv_header(&self) -> Vec<String> {
        let (n, m, b) = self.dims();
        let mut h = fixed_columns();
        h.extend(SAFETY_COLUMNS.iter().map(|c| c.to_string()));
        for i in 0..n {
            for c in ROBOT_COLUMNS {
                h.push(format!("robot{i}_{c}"));
            }
        }
        for k in 0..n {
            h.push(format!("slot{k}_x"));
            h.push(format!("slot{k}_y"));
        }
        for j in 0..m {
            for c in BOX_COLUMNS {
                h.push(format!("box{j}_{c}"));
            }
        }
        for k in 0..b {
            h.push(format!("beam{k}_angle"));
        }
        for i in 0..n {
            for k in 0..b {
                h.push(format!("robot{i}_lidar{k}"));
            }
        }
        h
    }

    /// (robots, boxes, beams).
    fn dims(&self) -> (usize, usize, usize) {
        let w = self.worlds.first();
        (
            w.map_or(0, |w| w.robots.len()),
            w.map_or(0, |w| w.boxes.len()),
            self.beam_angles.len(),
        )
    }

    /// The trace as CSV, one row per instant (docs/TRACE.md); `episode` is the
    /// episode's index in its evaluation run, repeated on every row.
    pub fn to_csv(&self, episode: usize) -> String {
        let (n, m, b) = self.dims();
        let rows: Vec<Vec<Cell>> = (0..self.worlds.len())
            .map(|k| {
                let w = &self.worlds[k];
                let f = &self.formations[k];
                let s = self.steps.get(k);
                let opt = |x: Option<f64>| x.map_or(Cell::Empty, Cell::Num);
                let mut r = vec![
                    Cell::Int(episode as u64),
                    Cell::Int(self.seed),
                    Cell::Int(k as u64),
                    Cell::Num(w.time),
                    Cell::Num(w.arena_width),
                    Cell::Num(w.arena_height),
                    Cell::Num(self.nest.0),
                    Cell::Num(self.nest.1),
                    Cell::Num(self.nest.2),
                    Cell::Num(w.robots.first().map_or(0.0, |r| r.radius)),
                    Cell::Num(f.pose.x),
                    Cell::Num(f.pose.y),
                    Cell::Num(f.pose.theta),
                    Cell::Num(f.radius),
                    Cell::Num(f.alpha),
                ];
                for d in 0..OBS_DIM {
                    r.push(opt(s.map(|s| s.obs[d])));
                }
                for d in 0..ACT_DIM {
                    r.push(opt(s.and_then(|s| s.action).map(|a| a[d])));
                }
                r.push(opt(s.and_then(|s| s.reward)));
                r.push(
                    s.and_then(|s| s.case)
                        .map_or(Cell::Empty, |c| Cell::Text(c.name())),
                );
                let z = s.map(|s| s.safety).unwrap_or_default();
                r.extend([
                    Cell::Int(z.robot_contacts as u64),
                    Cell::Num(z.robot_contact_s),
                    Cell::Int(z.wall_contacts as u64),
                    Cell::Num(z.wall_contact_s),
                    opt(z.min_wall_gap_m),
                    Cell::Num(z.peak_speed_near_mps),
                ]);
                for i in 0..n {
                    let rb = &w.robots[i];
                    let wh = s.and_then(|s| s.wheels.get(i));
                    r.push(Cell::Num(rb.x));
                    r.push(Cell::Num(rb.y));
                    r.push(Cell::Num(rb.theta));
                    r.push(opt(wh.map(|w| w.0)));
                    r.push(opt(wh.map(|w| w.1)));
                    r.push(
                        f.slot_of
                            .get(i)
                            .map_or(Cell::Empty, |&q| Cell::Int(q as u64)),
                    );
                }
                for k in 0..n {
                    let sl = f.slots.get(k);
                    r.push(opt(sl.map(|p| p.0)));
                    r.push(opt(sl.map(|p| p.1)));
                }
                for j in 0..m {
                    let bx = &w.boxes[j];
                    r.push(Cell::Num(bx.x));
                    r.push(Cell::Num(bx.y));
                    r.push(Cell::Num(bx.theta));
                    r.push(Cell::Num(bx.size));
                    r.push(Cell::Int(bx.delivered as u64));
                }
                for a in &self.beam_angles {
                    r.push(Cell::Num(*a));
                }
                for i in 0..n {
                    let scan = s.and_then(|s| s.lidar.get(i));
                    for q in 0..b {
                        r.push(opt(scan.and_then(|v| v.get(q)).copied()));
                    }
                }
                r
            })
            .collect();
        table_to_csv(&self.csv_header(), &rows)
    }

    /// Read a trace written by [`Trace::to_csv`]; `origin` (the file) names
    /// errors, with the line and the column.
    pub fn from_csv(text: &str, origin: &str) -> Result<Trace, EnvError> {
        let bad = |line: u64, col: &str, msg: String| {
            EnvError::Invalid(format!("{origin}: line {line}, column `{col}`: {msg}"))
        };
        let mut rd = csv::ReaderBuilder::new().from_reader(text.as_bytes());
        let header: Vec<String> = rd
            .headers()
            .map_err(|e| EnvError::Invalid(format!("{origin}: not a CSV trace: {e}")))?
            .iter()
            .map(str::to_string)
            .collect();
        let index: HashMap<&str, usize> = header
            .iter()
            .enumerate()
            .map(|(i, h)| (h.as_str(), i))
            .collect();
        let fixed = fixed_columns();
        for c in &fixed {
            if !index.contains_key(c.as_str()) {
                return Err(bad(1, c, "missing column (see docs/TRACE.md)".into()));
            }
        }
        let count = |f: &dyn Fn(usize) -> String| {
            (0..)
                .take_while(|&i| index.contains_key(f(i).as_str()))
                .count()
        };
        let n = count(&|i| format!("robot{i}_x"));
        let m = count(&|j| format!("box{j}_x"));
        let b = count(&|k| format!("beam{k}_angle"));
        let mut t = Trace::default();
        for (row, rec) in rd.records().enumerate() {
            let line = row as u64 + 2;
            let rec = rec.map_err(|e| EnvError::Invalid(format!("{origin}: line {line}: {e}")))?;
            let field = |name: &str| -> Result<&str, EnvError> {
                let i = *index
                    .get(name)
                    .ok_or_else(|| bad(1, name, "missing column (see docs/TRACE.md)".into()))?;
                Ok(rec.get(i).unwrap_or(""))
            };
            let opt = |name: &str| -> Result<Option<f64>, EnvError> {
                let v = field(name)?;
                if v.is_empty() {
                    return Ok(None);
                }
                v.parse::<f64>()
                    .map(Some)
                    .map_err(|_| bad(line, name, format!("expected a number, found {v:?}")))
            };
            let num = |name: &str| -> Result<f64, EnvError> {
                opt(name)?.ok_or_else(|| bad(line, name, "expected a number, found nothing".into()))
            };
            let int = |name: &str| -> Result<u64, EnvError> {
                let v = field(name)?;
                v.parse::<u64>()
                    .map_err(|_| bad(line, name, format!("expected a whole number, found {v:?}")))
            };
            if row == 0 {
                t.seed = int("seed")?;
                t.nest = (num("nest_x")?, num("nest_y")?, num("nest_radius")?);
                t.beam_angles = (0..b)
                    .map(|k| num(&format!("beam{k}_angle")))
                    .collect::<Result<_, _>>()?;
            }
            let radius = num("robot_radius")?;
            let mut robots = Vec::with_capacity(n);
            let mut wheels = Vec::with_capacity(n);
            let mut slot_of = Vec::with_capacity(n);
            for i in 0..n {
                let c = |s: &str| format!("robot{i}_{s}");
                robots.push(RobotShot {
                    x: num(&c("x"))?,
                    y: num(&c("y"))?,
                    theta: num(&c("theta"))?,
                    radius,
                });
                wheels.push((num(&c("vl"))?, num(&c("vr"))?));
                slot_of.push(int(&c("slot"))? as usize);
            }
            let mut boxes = Vec::with_capacity(m);
            for j in 0..m {
                let c = |s: &str| format!("box{j}_{s}");
                boxes.push(BoxShot {
                    x: num(&c("x"))?,
                    y: num(&c("y"))?,
                    theta: num(&c("theta"))?,
                    size: num(&c("size"))?,
                    delivered: int(&c("delivered"))? != 0,
                });
            }
            t.worlds.push(Snapshot {
                time: num("time")?,
                arena_width: num("arena_width")?,
                arena_height: num("arena_height")?,
                robots,
                boxes,
            });
            let slots = (0..n)
                .map(|k| Ok((num(&format!("slot{k}_x"))?, num(&format!("slot{k}_y"))?)))
                .collect::<Result<_, EnvError>>()?;
            t.formations.push(FormationShot {
                pose: Pose::new(
                    num("formation_x")?,
                    num("formation_y")?,
                    num("formation_theta")?,
                ),
                radius: num("formation_radius")?,
                alpha: num("formation_alpha")?,
                slots,
                slot_of,
            });
            let mut obs = [0.0; OBS_DIM];
            for (o, c) in obs.iter_mut().zip(&fixed[OBS_COL..OBS_COL + OBS_DIM]) {
                *o = num(c)?;
            }
            let act: Vec<Option<f64>> = fixed[ACT_COL..ACT_COL + ACT_DIM]
                .iter()
                .map(|c| opt(c))
                .collect::<Result<_, _>>()?;
            let action = if act.iter().all(Option::is_some) {
                let mut a = [0.0; ACT_DIM];
                for (a, v) in a.iter_mut().zip(&act) {
                    *a = v.unwrap_or_default();
                }
                Some(a)
            } else {
                None
            };
            let case = match field("case")? {
                "" => None,
                c => Some(RewardCase::from_name(c).ok_or_else(|| {
                    bad(
                        line,
                        "case",
                        format!("expected goal, approach, push or other, found {c:?}"),
                    )
                })?),
            };
            let lidar: Vec<Vec<f64>> = (0..n)
                .map(|i| {
                    (0..b)
                        .map(|k| opt(&format!("robot{i}_lidar{k}")))
                        .collect::<Result<Option<Vec<f64>>, _>>()
                })
                .collect::<Result<Option<Vec<_>>, _>>()?
                .unwrap_or_default();
            // Traces written before the safety columns read as no contacts.
            let has = |c: &str| index.contains_key(c);
            let or0 = |c: &str| -> Result<f64, EnvError> {
                Ok(if has(c) { opt(c)?.unwrap_or(0.0) } else { 0.0 })
            };
            let count = |c: &str| -> Result<usize, EnvError> {
                Ok(if has(c) { int(c)? as usize } else { 0 })
            };
            let safety = Safety {
                robot_contacts: count("robot_contacts")?,
                robot_contact_s: or0("robot_contact_s")?,
                wall_contacts: count("wall_contacts")?,
                wall_contact_s: or0("wall_contact_s")?,
                min_wall_gap_m: if has("min_wall_gap_m") {
                    opt("min_wall_gap_m")?
                } else {
                    None
                },
                peak_speed_near_mps: or0("peak_speed_near_mps")?,
            };
            t.steps.push(StepShot {
                obs,
                action,
                reward: opt("reward")?,
                case,
                wheels,
                lidar,
                safety,
            });
        }
        if t.worlds.is_empty() {
            return Err(EnvError::Invalid(format!(
                "{origin}: a trace needs at least one row"
            )));
        }
        Ok(t)
    }

    /// Read a trace CSV file.
    pub fn load_csv(path: &std::path::Path) -> Result<Trace, EnvError> {
        let text = std::fs::read_to_string(path).map_err(|error| EnvError::Read {
            what: "cannot read trace".into(),
            path: path.display().to_string(),
            error,
        })?;
        Trace::from_csv(&text, &path.display().to_string())
    }
}

impl Recorder<Foraging> for Trace {
    fn begin(&mut self, env: &Foraging, seed: u64) {
        Trace::begin(self, env, seed);
    }

    fn record(&mut self, env: &Foraging, obs: &[f64]) {
        Trace::record(self, env, obs);
    }

    fn acted(&mut self, env: &Foraging, action: &[f64], reward: f64) {
        Trace::acted(self, action, reward, env.last_case());
    }
}

/// Index of the first observation column in [`fixed_columns`].
const OBS_COL: usize = BEFORE_OBS.len();
/// Index of the first action column in [`fixed_columns`].
const ACT_COL: usize = OBS_COL + OBS_DIM;

/// The columns every trace file starts with, in order (docs/TRACE.md): those
/// of [`BEFORE_OBS`], `obs_<name>` for every observation term (the scenario's
/// table, `task/foraging/observation.rs`), then [`AFTER_OBS`].
pub fn fixed_columns() -> Vec<String> {
    let obs = TERMS.iter().map(|t| format!("obs_{}", t.name));
    BEFORE_OBS
        .iter()
        .map(|c| c.to_string())
        .chain(obs)
        .chain(AFTER_OBS.iter().map(|c| c.to_string()))
        .collect()
}

/// The fixed columns before the observation's.
const BEFORE_OBS: [&str; 15] = [
    "episode",
    "seed",
    "step",
    "time",
    "arena_width",
    "arena_height",
    "nest_x",
    "nest_y",
    "nest_radius",
    "robot_radius",
    "formation_x",
    "formation_y",
    "formation_theta",
    "formation_radius",
    "formation_alpha",
];

/// The fixed columns after the observation's: the action, reward and case.
const AFTER_OBS: [&str; 5] = ["act_trans", "act_rot", "act_scale", "reward", "case"];

/// The safety measures so far ([`Safety`]'s fields), after the fixed columns;
/// optional when reading (older traces have none).
const SAFETY_COLUMNS: [&str; 6] = [
    "robot_contacts",
    "robot_contact_s",
    "wall_contacts",
    "wall_contact_s",
    "min_wall_gap_m",
    "peak_speed_near_mps",
];

/// Per-robot columns `robot{i}_…`.
const ROBOT_COLUMNS: [&str; 6] = ["x", "y", "theta", "vl", "vr", "slot"];
/// Per-box columns `box{j}_…`.
const BOX_COLUMNS: [&str; 5] = ["x", "y", "theta", "size", "delivered"];
