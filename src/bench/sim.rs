//! `[sim]`: the simulator alone, physics steps, LiDAR scans and world clones.
use super::report::{stats, Figure, Section};
use super::setup::{drive, paper_world, time_physics};
use super::BenchOptions;
use forage_sim::RobotId;
use rand::SeedableRng;
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// The physics figures for 3 robots + 1 box (paper setting), single thread.
#[derive(Clone, Debug, Serialize)]
pub struct SimBench {
    /// Physics time step used (s).
    pub dt: f64,
    /// Physics steps per wall second (robots driving, noise on, no scans).
    pub steps_per_s: f64,
    /// Mean wall time of one physics step (µs) = 10⁶ / steps_per_s.
    pub step_us: f64,
    /// 13-beam LiDAR scans per wall second (noise on).
    pub scans_per_s: f64,
    /// Simulated robot-seconds per wall second, stepping physics and scanning each
    /// robot at 15 Hz (every 4th step at dt = 1/60 s); controllers not included.
    pub robot_s_per_wall_s: f64,
    /// Wall time to clone a prepared world (the episode reset) (µs).
    pub clone_us: f64,
    /// (min, max) over repeats of steps/s, step µs, scans/s, robot-s/s and clone µs.
    pub spread: [(f64, f64); 5],
}

/// Measure the simulator: physics steps/s, LiDAR scans/s, robot-seconds per wall
/// second and clone time, each the median of `opts.repeats` repeats.
pub fn bench_sim(opts: &BenchOptions) -> SimBench {
    let base = paper_world();
    let dt = base.dt();
    let n_steps = opts.scale(20_000);
    let n_scans = opts.scale(100_000);
    let n_clones = opts.scale(200_000);
    let mut steps = Vec::new();
    let mut scans = Vec::new();
    let mut robot_s = Vec::new();
    let mut clones = Vec::new();
    for rep in 0..opts.repeats {
        let mut rng = forage_sim::noise::SimRng::seed_from_u64(rep as u64);

        // Physics only.
        let mut w = base.clone();
        steps.push(n_steps as f64 / time_physics(&mut w, &mut rng, n_steps));

        // Scans only (robots spread over the arena from the previous run).
        let mut out = [0.0; 13];
        let t = Instant::now();
        for s in 0..n_scans {
            w.scan(RobotId(s % 3), &mut out);
            black_box(&out);
        }
        scans.push(n_scans as f64 / t.elapsed().as_secs_f64());

        // Physics + 15 Hz scans of every robot: simulated robot-seconds.
        let mut w = base.clone();
        let t = Instant::now();
        for s in 0..n_steps {
            if s % 40 == 0 {
                drive(&mut w, &mut rng);
            }
            if s % 4 == 0 {
                for i in 0..3 {
                    w.scan(RobotId(i), &mut out);
                }
                black_box(&out);
            }
            w.step();
        }
        robot_s.push(3.0 * n_steps as f64 * dt / t.elapsed().as_secs_f64());

        // Episode reset by clone.
        let t = Instant::now();
        for _ in 0..n_clones {
            black_box(black_box(&base).clone());
        }
        clones.push(t.elapsed().as_secs_f64() * 1e6 / n_clones as f64);
    }
    let (st, st0, st1) = stats(steps);
    let (sc, sc0, sc1) = stats(scans);
    let (rs, rs0, rs1) = stats(robot_s);
    let (cl, cl0, cl1) = stats(clones);
    SimBench {
        dt,
        steps_per_s: st,
        step_us: 1e6 / st,
        scans_per_s: sc,
        robot_s_per_wall_s: rs,
        clone_us: cl,
        spread: [
            (st0, st1),
            (1e6 / st1, 1e6 / st0),
            (sc0, sc1),
            (rs0, rs1),
            (cl0, cl1),
        ],
    }
}

impl SimBench {
    /// These figures as a report section.
    pub fn section(&self) -> Section {
        let f = |metric: &str, value: f64, unit: &str, (min, max): (f64, f64)| Figure {
            metric: metric.to_string(),
            value,
            unit: unit.to_string(),
            min,
            max,
        };
        Section {
            name: "sim".to_string(),
            setup: format!(
                "3 robots + 1 box, 5 x 5 m arena, dt = {:.4} s, noise on, 1 thread",
                self.dt
            ),
            figures: vec![
                f(
                    "physics steps/s",
                    self.steps_per_s,
                    "steps/s",
                    self.spread[0],
                ),
                f("physics step", self.step_us, "µs", self.spread[1]),
                f(
                    "LiDAR scans/s (13 beams)",
                    self.scans_per_s,
                    "scans/s",
                    self.spread[2],
                ),
                f(
                    "robot-seconds per wall-second (15 Hz scans)",
                    self.robot_s_per_wall_s,
                    "robot·s/s",
                    self.spread[3],
                ),
                f(
                    "world clone (episode reset)",
                    self.clone_us,
                    "µs",
                    self.spread[4],
                ),
            ],
        }
    }
}
