//! Throughput measurements behind `forage bench`.
//!
//! A report is a list of [`Section`]s (`sim`, `fuzzy`, `policy`, `cmaes`,
//! `strategies`, `episodes`, `split`, then `engines` and `split-fast`), each a list of named
//! figures. `sim`, `episodes` and `split` run the default engine (rapier);
//! `engines` measures both engines side by side on the same scenes and seeds. Every figure is the median
//! over several repeats (with the smallest and largest repeat), measured on one
//! thread unless its section says "all cores".
use crate::driver::{Driver, MlpDriver};
use crate::episode::{episode_seed, run_episode, run_many, SeedDomain};
use crate::swarm::zones;
use crate::swarm::{range_bearing, Controller, Targets};
use crate::task::foraging::{Foraging, ACT_DIM, OBS_DIM};
use forage_learn::{bench_ask_tell, bench_checkpoint, bench_generation, CmaMode};
use forage_policy::{BatchWorkspace, Mlp, PackedMlp, Scratch};
use forage_sim::{PhysicsEngine, Pose, RobotId, World, WorldConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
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
    /// Logical CPUs of the machine (= threads of the "all cores" figures).
    pub cpus: usize,
    /// Whether `--quick` was used.
    pub quick: bool,
    /// 1-minute load average when the run started (Linux only): above 0 means
    /// other work shared the cores, which lowers every figure, most of all the
    /// all-cores ones.
    pub load_average: Option<f64>,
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
    paper_world_on(PhysicsEngine::default())
}

/// [`paper_world`] on engine `engine`.
fn paper_world_on(engine: PhysicsEngine) -> World {
    scene_on(&config_on(engine))
}

/// The default world config on engine `engine`.
fn config_on(engine: PhysicsEngine) -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.physics.engine = engine;
    cfg
}

/// VMAS `transport`'s time step (s): one physics step, no substeps.
const VMAS_DT: f64 = 0.1;

/// The paper's scene at VMAS `transport`'s fidelity, for a like-for-like
/// comparison with its figure: dt = [`VMAS_DT`], one solver substep, no wheel
/// noise (VMAS has none; the robots, the box and the walls are the paper's).
fn vmas_world_on(engine: PhysicsEngine) -> World {
    let mut cfg = config_on(engine);
    cfg.physics.dt = VMAS_DT;
    cfg.physics.solver_iterations = 1;
    cfg.noise.actuator.enabled = false;
    scene_on(&cfg)
}

/// 3 robots around the nest and one box, on world config `cfg`.
fn scene_on(cfg: &WorldConfig) -> World {
    let mut w = World::new(cfg);
    for i in 0..3 {
        let a = i as f64 * std::f64::consts::TAU / 3.0;
        w.add_robot(Pose::new(0.25 * a.cos(), 0.25 * a.sin(), a));
    }
    w.add_box(Pose::new(1.2, 0.8, 0.3), cfg.boxes.size, cfg.boxes.mass);
    w.reseed(1);
    w
}

/// Give the robots fresh random commands (so they hit walls, each other and the
/// box like in training).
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

/// Seconds for `n_steps` physics steps of `w` under random commands (new ones
/// every macro step's worth of 40 steps).
fn time_physics(w: &mut World, rng: &mut forage_sim::noise::SimRng, n_steps: usize) -> f64 {
    let t = Instant::now();
    for s in 0..n_steps {
        if s % 40 == 0 {
            drive(w, rng);
        }
        w.step();
    }
    black_box(w.robot_pose(RobotId(0)));
    t.elapsed().as_secs_f64()
}

/// Simulated robot-seconds per wall-second of [`vmas_world_on`] on `engine` under
/// new random commands every step (VMAS's benchmark draws random actions every
/// step), `n_steps` steps from seed `rep`.
fn vmas_robot_seconds(engine: PhysicsEngine, rep: u64, n_steps: usize) -> f64 {
    let mut w = vmas_world_on(engine);
    let mut rng = forage_sim::noise::SimRng::seed_from_u64(rep);
    let t = Instant::now();
    for _ in 0..n_steps {
        drive(&mut w, &mut rng);
        w.step();
    }
    black_box(w.robot_pose(RobotId(0)));
    let secs = t.elapsed().as_secs_f64();
    n_steps as f64 * VMAS_DT * w.n_robots() as f64 / secs
}

/// A figure from its repeats: median, min and max.
fn figure(metric: &str, unit: &str, samples: Vec<f64>) -> Figure {
    let (value, min, max) = stats(samples);
    derived(metric, unit, value, min, max)
}

/// A figure derived from others, with its range given explicitly.
fn derived(metric: &str, unit: &str, value: f64, min: f64, max: f64) -> Figure {
    Figure {
        metric: metric.to_string(),
        value,
        unit: unit.to_string(),
        min,
        max,
    }
}

/// Run `f` on a fresh rayon pool of `threads` threads (0 = one per CPU).
fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(f),
        // A pool cannot be built only when the OS refuses threads: measure on
        // the global pool rather than not at all.
        Err(_) => f(),
    }
}

/// `n` pseudo-random rows of `dim` values in [lo, hi), deterministic.
fn random_rows(n: usize, dim: usize, lo: f64, hi: f64, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n * dim).map(|_| rng.random_range(lo..hi)).collect()
}

/// Fuzzy engine: evaluations/s of the paper's 16-rule base on varied inputs.
pub fn bench_fuzzy(opts: &BenchOptions) -> Section {
    let engine = forage_fuzzy::Engine::from_fll(crate::swarm::controller::PAPER_RULES)
        .expect("the shipped rules/paper.fll is tested to parse");
    let n = opts.scale(400_000);
    let (mut per_s, mut us, mut c_per_s, mut c_us) = (vec![], vec![], vec![], vec![]);
    for _ in 0..opts.repeats {
        let t = forage_fuzzy::measure_throughput(&engine, n);
        per_s.push(t.per_second());
        us.push(1e6 * t.seconds / t.evaluations.max(1) as f64);
        let t = forage_fuzzy::measure_compiled_throughput(&engine, n);
        c_per_s.push(t.per_second());
        c_us.push(1e6 * t.seconds / t.evaluations.max(1) as f64);
    }
    Section {
        name: "fuzzy".to_string(),
        setup: format!(
            "rules/paper.fll ({} rules, {} inputs), 256 random input sets cycled, 1 thread",
            engine.n_rules(),
            engine.n_inputs()
        ),
        figures: vec![
            figure("fuzzy evaluations/s (interpreter)", "evals/s", per_s),
            figure("fuzzy evaluation (interpreter)", "µs", us),
            figure(
                "fuzzy evaluations/s (compiled, what the robots run)",
                "evals/s",
                c_per_s,
            ),
            figure("fuzzy evaluation (compiled)", "µs", c_us),
        ],
    }
}

/// Policy network: single inferences/s and a batch-2048 forward + backward.
pub fn bench_policy(opts: &BenchOptions) -> Section {
    let sizes = [OBS_DIM, 64, 64, ACT_DIM];
    let mut mlp = Mlp::new(&sizes);
    mlp.init(3);
    const SETS: usize = 256;
    let xs = random_rows(SETS, OBS_DIM, -1.0, 1.0, 11);
    let n_inf = opts.scale(50_000);
    let batch = 2048;
    let xb = random_rows(batch, OBS_DIM, -1.0, 1.0, 12);
    let dout = random_rows(batch, ACT_DIM, -1.0, 1.0, 13);
    let n_upd = opts.scale(30);
    let mut grad = vec![0.0; mlp.n_params()];
    let mut ws = BatchWorkspace::new();
    let mut s = Scratch::new(&mlp);
    let mut out = [0.0; ACT_DIM];
    let packed = PackedMlp::new(&mlp);
    let mut inf = Vec::new();
    let mut inf_packed = Vec::new();
    let mut upd = Vec::new();
    for _ in 0..opts.repeats {
        for (packed_run, rates) in [(false, &mut inf), (true, &mut inf_packed)] {
            let mut sink = 0.0;
            let t = Instant::now();
            for k in 0..n_inf {
                let x = &xs[(k % SETS) * OBS_DIM..(k % SETS + 1) * OBS_DIM];
                if packed_run {
                    packed.forward_with(&mut s, black_box(x), &mut out);
                } else {
                    mlp.forward_with(&mut s, black_box(x), &mut out);
                }
                sink += out[0];
            }
            rates.push(n_inf as f64 / t.elapsed().as_secs_f64());
            black_box(sink);
        }

        let t = Instant::now();
        for _ in 0..n_upd {
            grad.fill(0.0);
            black_box(mlp.forward_batch(&mut ws, black_box(&xb), batch));
            mlp.backward(&mut ws, &dout, &mut grad, None);
            black_box(&grad);
        }
        upd.push(1e3 * t.elapsed().as_secs_f64() / n_upd as f64);
    }
    let us: Vec<f64> = inf.iter().map(|r| 1e6 / r).collect();
    let us_packed: Vec<f64> = inf_packed.iter().map(|r| 1e6 / r).collect();
    Section {
        name: "policy".to_string(),
        setup: format!(
            "MLP 6-64-64-3 tanh ({} params, f64), 1 thread",
            mlp.n_params()
        ),
        figures: vec![
            figure("policy inferences/s (single input)", "inf/s", inf),
            figure("policy inference", "µs", us),
            figure(
                "policy inferences/s (packed, MlpDriver)",
                "inf/s",
                inf_packed,
            ),
            figure("policy inference (packed)", "µs", us_packed),
            figure("batch-2048 forward + backward (PPO)", "ms", upd),
        ],
    }
}

/// CMA-ES figures that other sections reuse.
struct CmaFigures {
    section: Section,
    /// Median full-CMA generation on all cores (s).
    full_gen_all_s: f64,
    /// Eigendecomposition amortised per generation (s), if it was measured.
    eig_per_gen_s: Option<f64>,
}

/// CMA-ES at the policy's dimension: generation time (full and sep, 1 thread and
/// full on all cores) and, unless quick, the full eigendecomposition.
fn bench_cmaes(opts: &BenchOptions) -> CmaFigures {
    let n = Mlp::count_params(&[OBS_DIM, 64, 64, ACT_DIM]);
    let lambda = 8;
    let gens = if opts.quick { 1 } else { 3 };
    let reps = if opts.quick { 2 } else { 5 };
    let mut full1 = Vec::new();
    let mut sep1 = Vec::new();
    let mut full_all = Vec::new();
    let mut gap = 1;
    for _ in 0..reps {
        let b = on_threads(1, || {
            bench_generation(n, lambda, CmaMode::Full, gens, false)
        });
        gap = b.eigen_gap;
        full1.push(1e3 * b.generation_s);
        let b = on_threads(1, || {
            bench_generation(n, lambda, CmaMode::Sep, gens * 10, false)
        });
        sep1.push(1e3 * b.generation_s);
        let b = on_threads(0, || {
            bench_generation(n, lambda, CmaMode::Full, gens, false)
        });
        full_all.push(1e3 * b.generation_s);
    }
    let mut figures = vec![
        figure("full CMA-ES generation (ask + tell)", "ms", full1),
        figure("full CMA-ES generation, all cores", "ms", full_all.clone()),
        figure("sep-CMA-ES generation (ask + tell)", "ms", sep1),
    ];
    let mut eig_per_gen_s = None;
    let mut setup = format!(
        "n = {n}, λ = {lambda}, sphere fitness, 1 thread unless stated; eigendecomposition every {gap} generations"
    );
    if opts.quick {
        setup.push_str("; eigendecomposition skipped in --quick");
    } else {
        // One sample: it takes tens of seconds (faer, sequential).
        let b = on_threads(1, || bench_generation(n, lambda, CmaMode::Full, 1, true));
        figures.push(derived(
            "full eigendecomposition (1 sample)",
            "s",
            b.eigen_s,
            b.eigen_s,
            b.eigen_s,
        ));
        let per = b.eigen_s / b.eigen_gap.max(1) as f64;
        figures.push(derived(
            "  … amortised per generation",
            "ms",
            1e3 * per,
            1e3 * per,
            1e3 * per,
        ));
        eig_per_gen_s = Some(per);
        // Checkpoint writes (synced to disk), 3 samples of each kind.
        let dir = std::env::temp_dir().join(format!("forage-bench-ckpt-{}", std::process::id()));
        let runs: Vec<_> = (0..3)
            .filter_map(|_| bench_checkpoint(n, &dir).ok())
            .collect();
        let _ = std::fs::remove_dir_all(&dir);
        if let Some(b) = runs.first() {
            let mb = |x: u64| x as f64 / 1e6;
            setup.push_str(&format!(
                "; checkpoint {:.0} MB with the eigenbasis inline, {:.0} MB with it in a file of its own",
                mb(b.inline_bytes),
                mb(b.shared_bytes)
            ));
            let col = |f: fn(&forage_learn::CheckpointBench) -> f64| -> Vec<f64> {
                runs.iter().map(|b| 1e3 * f(b)).collect()
            };
            figures.push(figure(
                "checkpoint write, eigenbasis inline",
                "ms",
                col(|b| b.inline_s),
            ));
            figures.push(figure(
                "checkpoint write + new eigenbasis file",
                "ms",
                col(|b| b.new_basis_s),
            ));
            figures.push(figure(
                "checkpoint write, eigenbasis file current",
                "ms",
                col(|b| b.shared_basis_s),
            ));
        }
    }
    let (fa, _, _) = stats(full_all);
    CmaFigures {
        section: Section {
            name: "cmaes".to_string(),
            setup,
            figures,
        },
        full_gen_all_s: fa / 1e3,
        eig_per_gen_s,
    }
}

/// Every evolution strategy of `forage train --algo` at the policy's
/// dimension and its default population: the optimiser's cost per generation
/// (ask + tell on a sphere, no episodes), 1 thread and all cores.
fn bench_strategies(opts: &BenchOptions) -> Section {
    use forage_learn::{CmaEs, CmaOptions, OpenAiEs, OpenAiEsOptions, Pgpe, PgpeOptions};
    let sizes = [OBS_DIM, 64, 64, ACT_DIM];
    let n = Mlp::count_params(&sizes);
    let x0 = vec![0.0; n];
    let d = crate::train::TrainOptions::default();
    let textbook = d.textbook_cma_popsize();
    let es = |o: &BenchOptions| {
        let popsize = crate::train::TrainOptions::defaults(crate::train::algorithm("es")).popsize;
        let mut s = OpenAiEs::new(
            x0.clone(),
            OpenAiEsOptions {
                popsize,
                ..OpenAiEsOptions::default()
            },
        )
        .expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(10))
    };
    let pgpe = |o: &BenchOptions| {
        let popsize = crate::train::TrainOptions::defaults(crate::train::algorithm("pgpe")).popsize;
        let mut s = Pgpe::new(
            x0.clone(),
            PgpeOptions {
                popsize,
                ..PgpeOptions::default()
            },
        )
        .expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(10))
    };
    // SNES at its registry defaults (λ = 4 + 3 ln n), as `forage train --algo snes`.
    let snes_d = crate::train::TrainOptions::defaults(crate::train::algorithm("snes"));
    let snes = |o: &BenchOptions| {
        let opts = forage_learn::SnesOptions {
            popsize: Some(snes_d.popsize),
            ..forage_learn::SnesOptions::default()
        };
        let mut s = forage_learn::Snes::new(x0.clone(), opts).expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(10))
    };
    let sep = |o: &BenchOptions, lambda: usize| {
        let mut s = CmaEs::new(
            x0.clone(),
            0.1,
            CmaOptions {
                popsize: Some(lambda),
                mode: CmaMode::Sep,
                seed: 1,
            },
        )
        .expect("valid options");
        1e3 * bench_ask_tell(&mut s, o.scale(20))
    };
    let reps = if opts.quick { 2 } else { 5 };
    let mut rows: Vec<(String, Vec<f64>)> = vec![
        ("OpenAI-ES generation, λ = 200".into(), Vec::new()),
        (
            "OpenAI-ES generation, λ = 200, all cores".into(),
            Vec::new(),
        ),
        ("PGPE generation, λ = 200".into(), Vec::new()),
        ("PGPE generation, λ = 200, all cores".into(), Vec::new()),
        (
            format!("sep-CMA-ES generation, λ = {} (the default)", d.popsize),
            Vec::new(),
        ),
        (
            format!("sep-CMA-ES generation, λ = {textbook} (4 + 3 ln n)"),
            Vec::new(),
        ),
        (
            format!("SNES generation, λ = {}", snes_d.popsize),
            Vec::new(),
        ),
    ];
    for _ in 0..reps {
        rows[0].1.push(on_threads(1, || es(opts)));
        rows[1].1.push(on_threads(0, || es(opts)));
        rows[2].1.push(on_threads(1, || pgpe(opts)));
        rows[3].1.push(on_threads(0, || pgpe(opts)));
        rows[4].1.push(on_threads(1, || sep(opts, d.popsize)));
        rows[5].1.push(on_threads(1, || sep(opts, textbook)));
        rows[6].1.push(on_threads(1, || snes(opts)));
    }
    Section {
        name: "strategies".to_string(),
        setup: format!(
            "n = {n}, each strategy at its default population, ask + tell on a sphere \
             (no episodes), 1 thread unless stated; full CMA-ES (λ = 8, --preset paper) \
             is in [cmaes]"
        ),
        figures: rows
            .into_iter()
            .map(|(name, v)| figure(&name, "ms", v))
            .collect(),
    }
}

/// The episode driver used by the benches: a first-generation CMA-ES candidate
/// (`init` plus N(0, 0.1²) on every parameter), so the formation really moves.
fn bench_driver() -> MlpDriver {
    let mut mlp = Mlp::new(&[OBS_DIM, 64, 64, ACT_DIM]);
    mlp.init(7);
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    for p in mlp.flat_mut() {
        let z: f64 = rng.sample(rand_distr::StandardNormal);
        *p += 0.1 * z;
    }
    MlpDriver::new(mlp, None).expect("6-64-64-3 fits the foraging task")
}

/// The default environment (the paper's setting).
fn bench_env() -> Foraging {
    bench_env_on(PhysicsEngine::default())
}

/// The paper's setting on engine `engine`.
fn bench_env_on(engine: PhysicsEngine) -> Foraging {
    let mut cfg = crate::config::Config::default();
    cfg.world.physics.engine = engine;
    Foraging::new(&cfg.world, &cfg.swarm, &cfg.task).expect("the default config is valid")
}

/// Per-repeat samples of one engine in [`bench_engines`].
#[derive(Default)]
struct EngineSamples {
    step_us: Vec<f64>,
    scan_us: Vec<f64>,
    macro_per_s: Vec<f64>,
    /// Robot-seconds per wall-second at VMAS's settings ([`vmas_world_on`]).
    vmas_robot_s: Vec<f64>,
}

/// Both engines side by side: the physics step and the LiDAR scan on the paper's
/// scene, and whole episodes of the paper's setting with the policy in the loop
/// (the `episodes` driver), one thread. Repeats alternate between the engines so
/// drifting load hits both alike; each ratio is the median of the per-repeat
/// ratios (rapier time / fast time).
fn bench_engines(opts: &BenchOptions) -> Section {
    let engines = [PhysicsEngine::Rapier, PhysicsEngine::Fast];
    let n_steps = opts.scale(20_000);
    let n_scans = opts.scale(100_000);
    let episodes = if opts.quick { 1 } else { 2 };
    let driver = bench_driver();
    let mut samples: [EngineSamples; 2] = Default::default();
    on_threads(1, || {
        for rep in 0..opts.repeats {
            for (k, &e) in engines.iter().enumerate() {
                let base = paper_world_on(e);
                let mut rng = forage_sim::noise::SimRng::seed_from_u64(rep as u64);
                let mut w = base.clone();
                let secs = time_physics(&mut w, &mut rng, n_steps);
                samples[k].step_us.push(1e6 * secs / n_steps as f64);
                let mut out = [0.0; 13];
                let t = Instant::now();
                for s in 0..n_scans {
                    w.scan(RobotId(s % 3), &mut out);
                    black_box(&out);
                }
                samples[k]
                    .scan_us
                    .push(1e6 * t.elapsed().as_secs_f64() / n_scans as f64);
                samples[k]
                    .vmas_robot_s
                    .push(vmas_robot_seconds(e, rep as u64, n_steps));
                let mut env = bench_env_on(e);
                let mut d = driver.clone();
                let t = Instant::now();
                let mut steps = 0;
                for i in 0..episodes {
                    let seed = episode_seed(SeedDomain::Train, 96, rep as u64, i as u64);
                    steps += run_episode(&mut env, &mut d, seed, None).steps;
                }
                samples[k]
                    .macro_per_s
                    .push(steps as f64 / t.elapsed().as_secs_f64());
            }
        }
    });
    let [rapier, fast] = samples;
    // The fast engine on every core against one thread: the same batch of
    // episodes (24 = one default training generation's 8 candidates × 3), one
    // thread then all cores within each repeat.
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let fast_env = bench_env_on(PhysicsEngine::Fast);
    let batch = if opts.quick { 4 * cpus } else { 24 };
    let (mut fast1, mut fast_all) = (Vec::new(), Vec::new());
    for rep in 0..opts.repeats.min(3) {
        let seeds: Vec<u64> = (0..batch as u64)
            .map(|i| episode_seed(SeedDomain::Train, 95, rep as u64, i))
            .collect();
        for (threads, out) in [(1, &mut fast1), (0, &mut fast_all)] {
            let rate = on_threads(threads, || {
                let t = Instant::now();
                let steps: usize = run_many(&fast_env, &driver, &seeds)
                    .iter()
                    .map(|s| s.steps)
                    .sum();
                steps as f64 / t.elapsed().as_secs_f64()
            });
            out.push(rate);
        }
    }
    let ratio = |slow: &[f64], quick: &[f64], invert: bool| -> Vec<f64> {
        slow.iter()
            .zip(quick)
            .map(|(a, b)| if invert { b / a } else { a / b })
            .collect()
    };
    let macro_s = crate::config::Config::default().task.macro_step;
    let n_r = crate::config::Config::default().swarm.robots as f64;
    let mut figures = Vec::new();
    for (name, unit, r, f, invert) in [
        ("physics step", "µs", &rapier.step_us, &fast.step_us, false),
        (
            "LiDAR scan (13 beams)",
            "µs",
            &rapier.scan_us,
            &fast.scan_us,
            false,
        ),
        (
            "whole episodes: macro steps/s",
            "steps/s",
            &rapier.macro_per_s,
            &fast.macro_per_s,
            true,
        ),
    ] {
        figures.push(figure(&format!("{name}, rapier"), unit, r.clone()));
        figures.push(figure(&format!("{name}, fast"), unit, f.clone()));
        figures.push(figure(
            &format!("{name}: fast speed-up"),
            "×",
            ratio(r, f, invert),
        ));
    }
    for (name, v) in [("rapier", &rapier.macro_per_s), ("fast", &fast.macro_per_s)] {
        let ms: Vec<f64> = v.iter().map(|s| 700.0 * 1e3 / s).collect();
        figures.push(figure(&format!("700-step episode, {name}"), "ms", ms));
    }
    for (name, v) in [("rapier", &rapier.macro_per_s), ("fast", &fast.macro_per_s)] {
        let rs: Vec<f64> = v.iter().map(|s| s * macro_s * n_r).collect();
        figures.push(figure(
            &format!("robot-seconds per wall-second, {name}"),
            "robot·s/s",
            rs,
        ));
    }
    for (name, v) in [
        ("rapier", &rapier.vmas_robot_s),
        ("fast", &fast.vmas_robot_s),
    ] {
        figures.push(figure(
            &format!("robot-seconds per wall-second at VMAS's settings, {name}"),
            "robot·s/s",
            v.clone(),
        ));
    }
    figures.push(figure(
        "fast, 1 thread (batch): macro steps/s",
        "steps/s",
        fast1.clone(),
    ));
    figures.push(figure(
        &format!("fast, all cores ({cpus}): macro steps/s"),
        "steps/s",
        fast_all.clone(),
    ));
    figures.push(figure(
        "fast: all cores / 1 thread",
        "×",
        fast_all.iter().zip(&fast1).map(|(a, b)| a / b).collect(),
    ));
    Section {
        name: "engines".to_string(),
        setup: format!(
            "rapier vs fast, same scenes and seeds, 1 thread: {n_steps} physics steps and \
             {n_scans} scans of the 3-robot + 1-box scene, {episodes} episode(s) of \
             Config::default() with the `episodes` policy per repeat; speed-up = rapier \
             time / fast time, median of per-repeat ratios; VMAS's settings: the same scene \
             at dt = 0.1 s, one substep, no wheel noise, no LiDAR or controllers, new random \
             commands every step ({n_steps} steps); then {batch} fast episodes on 1 thread and \
             on all cores, per repeat"
        ),
        figures,
    }
}

/// Full episodes of the default task under a fixed random policy: one thread,
/// and all cores (24 episodes = one CMA-ES training iteration).
fn bench_episodes(opts: &BenchOptions, cma: &CmaFigures) -> Section {
    let template = bench_env();
    let driver = bench_driver();
    let (per_rep1, reps1) = if opts.quick { (1, 2) } else { (2, 5) };
    let reps_all = if opts.quick { 1 } else { 3 };
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());

    let mut steps1 = Vec::new();
    let mut eps1 = Vec::new();
    let mut max_steps = 0;
    for rep in 0..reps1 {
        let (steps, secs) = on_threads(1, || {
            let mut env = template.clone();
            let mut d = driver.clone();
            let t = Instant::now();
            let mut steps = 0;
            for i in 0..per_rep1 {
                let seed = episode_seed(SeedDomain::Train, 99, rep as u64, i as u64);
                steps += run_episode(&mut env, &mut d, seed, None).steps;
            }
            (steps, t.elapsed().as_secs_f64())
        });
        max_steps = max_steps.max(steps / per_rep1);
        steps1.push(steps as f64 / secs);
        eps1.push(per_rep1 as f64 / secs);
    }

    let mut steps_all = Vec::new();
    let mut eps_all = Vec::new();
    let mut iter_s = Vec::new();
    for rep in 0..reps_all {
        let seeds: Vec<u64> = (0..24)
            .map(|i| episode_seed(SeedDomain::Train, 98, rep as u64, i))
            .collect();
        let (steps, secs) = on_threads(0, || {
            let t = Instant::now();
            let stats = run_many(&template, &driver, &seeds);
            let steps: usize = stats.iter().map(|s| s.steps).sum();
            (steps, t.elapsed().as_secs_f64())
        });
        steps_all.push(steps as f64 / secs);
        eps_all.push(24.0 / secs);
        iter_s.push(secs);
    }
    let (s1, s1lo, s1hi) = stats(steps1.clone());
    let (sa, salo, sahi) = stats(steps_all.clone());
    let (it, itlo, ithi) = stats(iter_s.clone());
    let eig = cma.eig_per_gen_s.unwrap_or(0.0);
    let gen = cma.full_gen_all_s + eig;
    let mut figures = vec![
        figure("macro steps/s, 1 thread", "steps/s", steps1),
        figure("episodes/s, 1 thread", "episodes/s", eps1),
        figure(
            &format!("macro steps/s, all cores ({cpus})"),
            "steps/s",
            steps_all,
        ),
        figure(
            &format!("episodes/s, all cores ({cpus})"),
            "episodes/s",
            eps_all,
        ),
        derived(
            "all cores / 1 thread (macro steps/s)",
            "×",
            sa / s1,
            salo / s1hi,
            sahi / s1lo,
        ),
        figure("training iteration: 24 episodes, all cores", "s", iter_s),
        derived(
            "CMA-ES iteration ≈ 24 episodes + generation",
            "s",
            it + gen,
            itlo + gen,
            ithi + gen,
        ),
    ];
    // Physics steps per wall second inside episodes, for comparison with `sim`.
    let ppm = template.physics_per_macro() as f64;
    figures.push(derived(
        "simulated physics steps/s, all included, 1 thr.",
        "steps/s",
        s1 * ppm,
        s1lo * ppm,
        s1hi * ppm,
    ));
    Section {
            name: "episodes".to_string(),
            setup: format!(
                "Config::default() (3 robots, 1 box, ≤ 700 macro steps of 2/3 s; here {max_steps} steps/episode), \
                 fixed random 6-64-64-3 policy (a first-generation CMA-ES candidate); \
                 CMA-ES iteration adds the all-cores full generation{}",
                if cma.eig_per_gen_s.is_some() {
                    " and the amortised eigendecomposition"
                } else {
                    " (eigendecomposition not measured in --quick)"
                }
            ),
            figures,
    }
}

/// Where a macro step's time goes: a replica of `Swarm::run` + the policy call,
/// timed per part, on one episode of the default task (1 thread), beside the
/// uninstrumented episode of the same seed. Scans of all robots run before their
/// fuzzy evaluations (commands only act at the next physics step, so the order
/// does not change the simulation).
fn bench_split(opts: &BenchOptions, engine: PhysicsEngine) -> Section {
    let mut env = bench_env_on(engine);
    let mut driver = bench_driver();
    let mut ctrl = Controller::paper();
    let steps = crate::config::Config::default().task.max_steps;
    let reps = if opts.quick { 1 } else { 3 };
    let ppm = env.physics_per_macro();
    let cfg = crate::config::Config::default();
    let every = ((1.0 / cfg.swarm.control_hz) / env.world.dt())
        .round()
        .max(1.0) as usize;
    let fcfg = cfg.swarm.formation.clone();
    let half = (cfg.world.arena.width / 2.0, cfg.world.arena.height / 2.0);
    let n_r = env.swarm.robots.len();
    let beams = cfg.world.lidar.angles_deg.len();
    let mut parts: [Vec<f64>; 5] = Default::default();
    let mut real = Vec::new();
    on_threads(1, || {
        for rep in 0..reps {
            let mut t_phys = 0.0;
            let mut t_scan = 0.0;
            let mut t_fuzzy = 0.0;
            let mut t_policy = 0.0;
            let mut t_other = 0.0;
            let mut obs = [0.0; OBS_DIM];
            let mut act = [0.0; ACT_DIM];
            let mut scan = vec![0.0; beams];
            let mut z = Vec::with_capacity(n_r);
            let mut cmd = vec![(0.0, 0.0); n_r];
            let seed = episode_seed(SeedDomain::Train, 97, rep as u64, 0);
            // The real thing first, as the reference total.
            let t = Instant::now();
            let st = run_episode(&mut env, &mut driver, seed, None);
            real.push(1e6 * t.elapsed().as_secs_f64() / st.steps.max(1) as f64);
            env.reset_episode(seed);
            env.observe(&mut obs);
            driver.reset();
            let robots = env.swarm.robots.clone();
            let period = every as f64 * env.world.dt();
            let mut tick: usize = 0;
            // Kept across ticks, as Swarm::run keeps them.
            let mut targets = Targets::new();
            for _ in 0..steps {
                let t = Instant::now();
                driver.act(&env, &obs, &mut act);
                t_policy += t.elapsed().as_secs_f64();
                let t = Instant::now();
                let clip = |v: f64| v.clamp(-1.0, 1.0);
                let rates = [
                    clip(act[0]) * fcfg.max_speed,
                    clip(act[1]) * fcfg.max_turn_rate,
                    clip(act[2]) * fcfg.max_scale_rate,
                ];
                let pos = env.swarm.positions(&env.world);
                env.swarm.formation.reassign(&pos);
                t_other += t.elapsed().as_secs_f64();
                for _ in 0..ppm {
                    if tick.is_multiple_of(every) {
                        let t = Instant::now();
                        let pos = env.swarm.positions(&env.world);
                        env.swarm.formation.advance_with(
                            rates,
                            period,
                            &fcfg,
                            &pos,
                            half,
                            &mut targets,
                        );
                        t_other += t.elapsed().as_secs_f64();
                        let t = Instant::now();
                        z.clear();
                        for &r in &robots {
                            env.world.scan(r, &mut scan);
                            z.push(zones(&scan));
                        }
                        t_scan += t.elapsed().as_secs_f64();
                        let t = Instant::now();
                        let tg = targets.of(&env.swarm.formation);
                        for (i, &r) in robots.iter().enumerate() {
                            let (d, a) = range_bearing(env.world.robot_pose(r), tg[i]);
                            cmd[i] = ctrl.command(z[i], d, a);
                        }
                        t_fuzzy += t.elapsed().as_secs_f64();
                        for (i, &r) in robots.iter().enumerate() {
                            env.world.set_command(r, cmd[i].0, cmd[i].1);
                        }
                    }
                    tick += 1;
                    let t = Instant::now();
                    env.world.step();
                    t_phys += t.elapsed().as_secs_f64();
                }
                let t = Instant::now();
                env.observe(&mut obs);
                t_other += t.elapsed().as_secs_f64();
            }
            let k = 1e6 / steps as f64;
            for (v, x) in parts
                .iter_mut()
                .zip([t_phys, t_scan, t_fuzzy, t_policy, t_other])
            {
                v.push(x * k);
            }
        }
    });
    let medians: Vec<f64> = parts.iter().map(|v| stats(v.clone()).0).collect();
    let total: f64 = medians.iter().sum();
    let names = [
        format!("physics ({ppm} steps)"),
        format!("LiDAR ({} scans)", n_r * ppm.div_ceil(every)),
        format!("fuzzy ({} evaluations)", n_r * ppm.div_ceil(every)),
        "policy (1 inference)".to_string(),
        "formation + observation".to_string(),
    ];
    let mut figures: Vec<Figure> = names
        .iter()
        .zip(parts)
        .map(|(n, v)| figure(&format!("{n} per macro step"), "µs", v))
        .collect();
    figures.push(derived(
        "sum of the parts per macro step",
        "µs",
        total,
        total,
        total,
    ));
    figures.push(figure("uninstrumented macro step (same seed)", "µs", real));
    for (n, m) in [
        "physics",
        "LiDAR",
        "fuzzy",
        "policy",
        "formation + observation",
    ]
    .iter()
    .zip(&medians)
    {
        let p = 100.0 * m / total;
        figures.push(derived(&format!("share: {n}"), "%", p, p, p));
    }
    Section {
        name: match engine {
            PhysicsEngine::Rapier => "split".to_string(),
            e => format!("split-{}", e.name()),
        },
        setup: format!(
            "{} engine; one macro step = {ppm} physics steps, control every {every} steps \
             ({:.0} Hz); instrumented replica of an episode ({steps} steps), 1 thread",
            engine.name(),
            cfg.swarm.control_hz
        ),
        figures,
    }
}

/// The 1-minute load average from `/proc/loadavg`, if there is one.
fn load_average() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Run every benchmark section.
pub fn run_all(opts: &BenchOptions) -> BenchReport {
    let load_average = load_average();
    let sim = bench_sim(opts).section();
    let fuzzy = bench_fuzzy(opts);
    let policy = bench_policy(opts);
    let cma = bench_cmaes(opts);
    let strategies = bench_strategies(opts);
    let ep = bench_episodes(opts, &cma);
    let split = bench_split(opts, PhysicsEngine::Rapier);
    let engines = bench_engines(opts);
    let split_fast = bench_split(opts, PhysicsEngine::Fast);
    BenchReport {
        cpus: std::thread::available_parallelism().map_or(1, |n| n.get()),
        quick: opts.quick,
        load_average,
        sections: vec![
            sim,
            fuzzy,
            policy,
            cma.section,
            strategies,
            ep,
            split,
            engines,
            split_fast,
        ],
    }
}

impl BenchReport {
    /// The report as `forage bench --json` prints it: the sections and, under
    /// `inputs`, what produced them (the same keys as eval's and sweep's where
    /// they apply).
    pub fn to_json(&self, opts: &BenchOptions, wall_time_s: f64) -> serde_json::Value {
        let mut v = serde_json::to_value(self).expect("a bench report serialises");
        v["inputs"] = serde_json::json!({
            "command": "bench",
            "quick": opts.quick,
            "repeats": opts.repeats,
            "threads": self.cpus,
            "git_commit": crate::train::run::GIT_COMMIT,
            "wall_time_s": wall_time_s,
        });
        v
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
            "forage bench{} — medians over repeats, 1 thread unless stated ({} CPUs on this machine{})\n",
            if self.quick { " --quick" } else { "" },
            self.cpus,
            match self.load_average {
                Some(l) => format!(", load average {l:.2} at start"),
                None => String::new(),
            }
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
mod tests;
