//! What the robots did near obstacles (issue #35's safety measures): contacts
//! between robots and with the walls, counted and timed, the closest approach
//! to a wall and the peak commanded speed near an obstacle. Measured from the
//! world's geometry at the end of every control period (15 Hz by default: the
//! instants the robots sense and act), so both engines and every lower layer
//! (fuzzy rules, go-to-point, direct wheel commands) are measured alike. A bump
//! shorter than a period can fall between two samples; sampling every physics
//! step instead cost 6 % of a 50-robot episode on the fast engine, this 2 %
//! (`forage baseline --engine fast --config configs/scale/robots-50.toml`,
//! 8 episodes, one thread, against the code without it).
use serde::{Deserialize, Serialize};

use crate::sim::{RobotId, World};

/// A robot touches another robot or a wall when the gap between them is below
/// this (m): the engines let bodies in contact overlap or part by a few mm.
pub const TOUCH_M: f64 = 0.01;

/// A robot is near an obstacle when a wall or another robot is within this
/// gap (m) of its body: where the paper's rules (Table 1, `rules/paper.fll`)
/// start to call a LiDAR zone `emer`.
pub const NEAR_M: f64 = 0.2;

/// One episode's safety measures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Safety {
    /// Robot–robot contacts begun (a pair coming within [`TOUCH_M`] counts once
    /// until it parts again).
    pub robot_contacts: usize,
    /// Time (s) pairs of robots spent in contact, summed over pairs.
    pub robot_contact_s: f64,
    /// Robot–wall contacts begun (per robot, as for robots).
    pub wall_contacts: usize,
    /// Time (s) robots spent touching a wall, summed over robots.
    pub wall_contact_s: f64,
    /// The smallest gap (m) between a robot's body and a wall; `None` before
    /// the first physics step.
    pub min_wall_gap_m: Option<f64>,
    /// The highest forward speed (m/s) a robot's lower layer drove it at while
    /// within [`NEAR_M`] of a wall or of another robot; 0 if none ever was.
    /// The commanded speed, not the body's: a bump's impulse is a contact,
    /// counted above, not a choice of the controller.
    pub peak_speed_near_mps: f64,
}

/// Accumulates [`Safety`] step by step; keeps what the last step touched so a
/// contact that lasts counts once.
#[derive(Clone, Debug, Default)]
pub struct SafetyWatch {
    totals: Safety,
    /// Pair-steps and robot-steps in contact, and the step (s): times are
    /// counted in steps and multiplied once, so they do not drift.
    pair_steps: u64,
    wall_steps: u64,
    dt: f64,
    /// Robots touching a wall at the last sample.
    on_wall: Vec<bool>,
    /// Pairs (i < j) in contact at the last sample, sorted.
    pairs: Vec<(u32, u32)>,
    /// Buffers kept between samples.
    now: Vec<(u32, u32)>,
    /// Robots as (x, y, index), sorted by x at the last sample.
    order: Vec<(f64, f64, u32)>,
    xy: Vec<(f64, f64)>,
    near: Vec<bool>,
}

impl SafetyWatch {
    /// Forget the episode so far.
    pub fn reset(&mut self) {
        self.totals = Safety::default();
        (self.pair_steps, self.wall_steps) = (0, 0);
        self.on_wall.clear();
        self.pairs.clear();
    }

    /// The measures so far.
    pub fn totals(&self) -> Safety {
        Safety {
            robot_contact_s: self.pair_steps as f64 * self.dt,
            wall_contact_s: self.wall_steps as f64 * self.dt,
            ..self.totals
        }
    }

    /// Sample the robots, `dt` seconds after the last sample.
    pub fn sample(&mut self, world: &World, robots: &[RobotId], dt: f64) {
        let cfg = world.config();
        let r = cfg.robot.radius;
        let (hw, hh) = (cfg.arena.width / 2.0, cfg.arena.height / 2.0);
        let n = robots.len();
        self.on_wall.resize(n, false);
        self.dt = dt;
        self.near.clear();
        self.near.resize(n, false);
        if self.order.len() != n {
            self.order = (0..n as u32).map(|i| (0.0, 0.0, i)).collect();
            self.xy = vec![(0.0, 0.0); n];
        }
        let t = &mut self.totals;
        for (i, &id) in robots.iter().enumerate() {
            let p = world.robot_pose(id);
            let gap = (hw - p.x.abs()).min(hh - p.y.abs()) - r;
            t.min_wall_gap_m = Some(t.min_wall_gap_m.map_or(gap, |m| m.min(gap)));
            let touching = gap < TOUCH_M;
            if touching {
                self.wall_steps += 1;
                if !self.on_wall[i] {
                    t.wall_contacts += 1;
                }
            }
            self.on_wall[i] = touching;
            self.near[i] = gap < NEAR_M;
            self.xy[i] = (p.x, p.y);
        }
        // Sweep and prune on x: only robots within reach in x are compared, so
        // a hundred robots cost ~n, not n². The order is kept from the last
        // step, when the robots were nearly where they are: insertion sort.
        for o in self.order.iter_mut() {
            (o.0, o.1) = self.xy[o.2 as usize];
        }
        for a in 1..n {
            let mut b = a;
            while b > 0 && self.order[b - 1].0 > self.order[b].0 {
                self.order.swap(b - 1, b);
                b -= 1;
            }
        }
        let reach = 2.0 * r + NEAR_M;
        self.now.clear();
        for a in 0..n {
            let (xa, ya, ia) = self.order[a];
            for &(xb, yb, ib) in &self.order[a + 1..] {
                let dx = xb - xa;
                if dx >= reach {
                    break;
                }
                let d2 = dx * dx + (yb - ya) * (yb - ya);
                if d2 >= reach * reach {
                    continue;
                }
                let gap = d2.sqrt() - 2.0 * r;
                self.near[ia as usize] = true;
                self.near[ib as usize] = true;
                if gap < TOUCH_M {
                    self.now.push((ia.min(ib), ia.max(ib)));
                }
            }
        }
        self.now.sort_unstable();
        self.pair_steps += self.now.len() as u64;
        t.robot_contacts += self
            .now
            .iter()
            .filter(|p| self.pairs.binary_search(p).is_err())
            .count();
        std::mem::swap(&mut self.pairs, &mut self.now);
        for (i, &id) in robots.iter().enumerate() {
            if self.near[i] {
                let (vl, vr) = world.wheel_speeds(id);
                t.peak_speed_near_mps = t.peak_speed_near_mps.max((vl + vr).abs() / 2.0);
            }
        }
    }
}

/// [`Safety`] over many episodes: means per episode, and the worst episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SafetySummary {
    /// Robot–robot contacts begun, per episode.
    pub robot_contacts: f64,
    /// Seconds of robot–robot contact (pair-seconds), per episode.
    pub robot_contact_s: f64,
    /// Robot–wall contacts begun, per episode.
    pub wall_contacts: f64,
    /// Seconds of robot–wall contact (robot-seconds), per episode.
    pub wall_contact_s: f64,
    /// The closest any robot came to a wall (m; body to wall); null with no episodes.
    pub min_wall_gap_m: Option<f64>,
    /// The mean over episodes of each episode's closest approach to a wall (m).
    pub mean_min_wall_gap_m: Option<f64>,
    /// The highest speed near an obstacle in any episode (m/s).
    pub peak_speed_near_mps: f64,
    /// The mean over episodes of each episode's peak speed near an obstacle (m/s).
    pub mean_peak_speed_near_mps: f64,
}

impl SafetySummary {
    /// Summarise episodes (sums in order, so the figures are deterministic).
    pub fn of<'a>(episodes: impl IntoIterator<Item = &'a Safety>) -> SafetySummary {
        let all: Vec<&Safety> = episodes.into_iter().collect();
        let n = all.len().max(1) as f64;
        let mean = |f: fn(&Safety) -> f64| all.iter().map(|s| f(s)).sum::<f64>() / n;
        let gaps: Vec<f64> = all.iter().filter_map(|s| s.min_wall_gap_m).collect();
        SafetySummary {
            robot_contacts: mean(|s| s.robot_contacts as f64),
            robot_contact_s: mean(|s| s.robot_contact_s),
            wall_contacts: mean(|s| s.wall_contacts as f64),
            wall_contact_s: mean(|s| s.wall_contact_s),
            min_wall_gap_m: gaps.iter().copied().reduce(f64::min),
            mean_min_wall_gap_m: (!gaps.is_empty())
                .then(|| gaps.iter().sum::<f64>() / gaps.len() as f64),
            peak_speed_near_mps: all
                .iter()
                .map(|s| s.peak_speed_near_mps)
                .fold(0.0, f64::max),
            mean_peak_speed_near_mps: mean(|s| s.peak_speed_near_mps),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Pose, WorldConfig};

    fn world_with(poses: &[Pose]) -> (World, Vec<RobotId>) {
        let mut w = World::new(&WorldConfig::default());
        let ids = poses.iter().map(|&p| w.add_robot(p)).collect();
        (w, ids)
    }

    /// Drive robots with constant wheel commands for `secs`, sampling every step.
    fn drive(w: &mut World, ids: &[RobotId], cmd: &[(f64, f64)], secs: f64) -> Safety {
        let mut watch = SafetyWatch::default();
        let steps = (secs / w.dt()).round() as usize;
        for _ in 0..steps {
            for (&id, &(v, om)) in ids.iter().zip(cmd) {
                w.set_command(id, v, om);
            }
            w.step();
            watch.sample(w, ids, w.dt());
        }
        watch.totals()
    }

    #[test]
    fn a_free_drive_touches_nothing() {
        // Two robots side by side, 1 m apart, driving in parallel through the middle.
        let (mut w, ids) = world_with(&[Pose::new(-1.0, -0.5, 0.0), Pose::new(-1.0, 0.5, 0.0)]);
        let s = drive(&mut w, &ids, &[(0.15, 0.0); 2], 6.0);
        assert_eq!((s.robot_contacts, s.wall_contacts), (0, 0));
        assert_eq!((s.robot_contact_s, s.wall_contact_s), (0.0, 0.0));
        assert_eq!(s.peak_speed_near_mps, 0.0, "nothing was near: {s:?}");
        let gap = s.min_wall_gap_m.unwrap();
        assert!(gap > 1.0, "closest wall approach {gap}");
    }

    #[test]
    fn a_head_on_collision_counts_once_and_is_timed() {
        // Two robots 0.6 m apart driving at each other; they meet within 2 s
        // and keep pushing for the rest.
        let (mut w, ids) = world_with(&[
            Pose::new(-0.3, 0.0, 0.0),
            Pose::new(0.3, 0.0, std::f64::consts::PI),
        ]);
        let s = drive(&mut w, &ids, &[(0.15, 0.0); 2], 4.0);
        assert_eq!(s.robot_contacts, 1, "{s:?}");
        assert!(s.robot_contact_s > 1.5 && s.robot_contact_s < 4.0, "{s:?}");
        assert_eq!(s.wall_contacts, 0, "{s:?}");
        // They came near each other at speed.
        assert!(s.peak_speed_near_mps > 0.1, "{s:?}");
    }

    #[test]
    fn driving_into_a_wall_counts_a_wall_contact() {
        let cfg = WorldConfig::default();
        let x = cfg.arena.width / 2.0 - 0.5;
        let (mut w, ids) = world_with(&[Pose::new(x, 0.0, 0.0)]);
        let s = drive(&mut w, &ids, &[(0.15, 0.0)], 6.0);
        assert_eq!(s.wall_contacts, 1, "{s:?}");
        assert!(s.wall_contact_s > 1.0, "{s:?}");
        assert!(s.min_wall_gap_m.unwrap() < TOUCH_M, "{s:?}");
        assert_eq!(s.robot_contacts, 0);
    }

    #[test]
    fn the_summary_means_and_worsts() {
        let a = Safety {
            robot_contacts: 2,
            robot_contact_s: 1.0,
            min_wall_gap_m: Some(0.3),
            peak_speed_near_mps: 0.1,
            ..Safety::default()
        };
        let b = Safety {
            wall_contacts: 4,
            min_wall_gap_m: Some(0.1),
            peak_speed_near_mps: 0.3,
            ..Safety::default()
        };
        let s = SafetySummary::of([&a, &b]);
        assert_eq!(s.robot_contacts, 1.0);
        assert_eq!(s.wall_contacts, 2.0);
        assert_eq!(s.robot_contact_s, 0.5);
        assert_eq!(s.min_wall_gap_m, Some(0.1));
        assert!((s.mean_min_wall_gap_m.unwrap() - 0.2).abs() < 1e-12);
        assert_eq!(s.peak_speed_near_mps, 0.3);
        assert!((s.mean_peak_speed_near_mps - 0.2).abs() < 1e-12);
        assert_eq!(SafetySummary::of([]).min_wall_gap_m, None);
    }
}
