//! Throughput measurements behind `forage bench`.
//!
//! A report is a list of [`Section`]s (one per part of the system: `sim` here;
//! fuzzy, policy, CMA-ES, ... add their own), each a list of named figures. Every
//! figure is the median over several repeats, measured on one thread.
use forage_sim::{Pose, RobotId, World, WorldConfig};
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use std::hint::black_box;
use std::time::Instant;

/// How long to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// Fewer, shorter repeats (seconds instead of tens of seconds; noisier figures).
    pub quick: bool,
    /// Repeats per figure; the median is reported.
    pub repeats: usize,
}

impl BenchOptions {
    /// The defaults for a full (`quick = false`) or quick run.
    pub fn new(quick: bool) -> BenchOptions {
        BenchOptions {
            quick,
            repeats: if quick { 3 } else { 7 },
        }
    }

    /// `full` for a normal run, `full / 10` (at least 1) for a quick one.
    fn scale(&self, full: usize) -> usize {
        if self.quick {
            (full / 10).max(1)
        } else {
            full
        }
    }
}

/// One measured figure.
#[derive(Clone, Debug, Serialize)]
pub struct Figure {
    /// What was measured, e.g. `physics steps/s`.
    pub metric: String,
    /// Median over the repeats.
    pub value: f64,
    /// Unit of `value`.
    pub unit: String,
    /// Smallest and largest repeat (same unit), to show the spread.
    pub min: f64,
    /// Largest repeat.
    pub max: f64,
}

/// The figures of one part of the system.
#[derive(Clone, Debug, Serialize)]
pub struct Section {
    /// Short name, e.g. `sim`.
    pub name: String,
    /// What the figures were measured on.
    pub setup: String,
    /// The figures, in display order.
    pub figures: Vec<Figure>,
}

/// A whole `forage bench` run.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Logical CPUs of the machine (the figures themselves are single-threaded).
    pub cpus: usize,
    /// Whether `--quick` was used.
    pub quick: bool,
    /// One section per part.
    pub sections: Vec<Section>,
}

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

/// Median, min and max of `xs` (not empty).
fn stats(mut xs: Vec<f64>) -> (f64, f64, f64) {
    xs.sort_by(|a, b| a.total_cmp(b));
    let n = xs.len();
    let med = if n % 2 == 1 {
        xs[n / 2]
    } else {
        0.5 * (xs[n / 2 - 1] + xs[n / 2])
    };
    (med, xs[0], xs[n - 1])
}

/// The paper's scene: 3 robots in the nest, one 0.2 m 1 kg box, default noise.
fn paper_world() -> World {
    let cfg = WorldConfig::default();
    let mut w = World::new(&cfg);
    for i in 0..3 {
        let a = i as f64 * std::f64::consts::TAU / 3.0;
        w.add_robot(Pose::new(0.25 * a.cos(), 0.25 * a.sin(), a));
    }
    w.add_box(Pose::new(1.2, 0.8, 0.3), cfg.boxes.size, cfg.boxes.mass);
    w.reseed(1);
    w
}

/// Drive the robots with fresh random commands (so they hit walls, each other and
/// the box like in training) every `every` steps.
fn drive(w: &mut World, rng: &mut forage_sim::noise::SimRng) {
    for i in 0..w.n_robots() {
        let v = rng.random_range(0.05..0.3);
        let om = rng.random_range(-1.5..1.5);
        w.set_command(RobotId(i), v, om);
    }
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
        let t = Instant::now();
        for s in 0..n_steps {
            if s % 40 == 0 {
                drive(&mut w, &mut rng);
            }
            w.step();
        }
        black_box(w.robot_pose(RobotId(0)));
        steps.push(n_steps as f64 / t.elapsed().as_secs_f64());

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

/// Run every benchmark section.
pub fn run_all(opts: &BenchOptions) -> BenchReport {
    BenchReport {
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        quick: opts.quick,
        sections: vec![bench_sim(opts).section()],
    }
}

/// A figure with thousands separators (≥ 1000) or 3 significant digits.
fn fmt_value(v: f64) -> String {
    if v >= 1000.0 {
        let s = format!("{:.0}", v);
        let b = s.as_bytes();
        let mut out = String::new();
        for (i, c) in b.iter().enumerate() {
            if i > 0 && (b.len() - i) % 3 == 0 {
                out.push(',');
            }
            out.push(*c as char);
        }
        out
    } else if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

impl BenchReport {
    /// A plain-text table, one block per section.
    pub fn to_table(&self) -> String {
        let mut s = format!(
            "forage bench{} — medians, single thread ({} CPUs on this machine)\n",
            if self.quick { " --quick" } else { "" },
            self.cpus
        );
        for sec in &self.sections {
            s.push_str(&format!("\n[{}] {}\n", sec.name, sec.setup));
            for f in &sec.figures {
                s.push_str(&format!(
                    "  {:<46} {:>12} {:<10} (range {} – {})\n",
                    f.metric,
                    fmt_value(f.value),
                    f.unit,
                    fmt_value(f.min),
                    fmt_value(f.max)
                ));
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_and_format() {
        assert_eq!(stats(vec![3.0, 1.0, 2.0]), (2.0, 1.0, 3.0));
        assert_eq!(stats(vec![4.0, 1.0, 2.0, 3.0]).0, 2.5);
        assert_eq!(fmt_value(1234567.0), "1,234,567");
        assert_eq!(fmt_value(5.4321), "5.43");
    }

    #[test]
    fn quick_sim_bench_runs() {
        let opts = BenchOptions {
            quick: true,
            repeats: 1,
        };
        let b = bench_sim(&opts);
        assert!(b.steps_per_s > 0.0 && b.scans_per_s > 0.0 && b.clone_us > 0.0);
        let sec = b.section();
        assert_eq!(sec.figures.len(), 5);
    }
}
