//! The scenes, episode drivers and thread pools the sections measure on.
use crate::driver::MlpDriver;
use crate::task::foraging::{Foraging, ACT_DIM, OBS_DIM};
use forage_policy::Mlp;
use forage_sim::{PhysicsEngine, Pose, RobotId, World, WorldConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::time::Instant;

/// The paper's scene: 3 robots in the nest, one 0.2 m 1 kg box, default noise.
pub(super) fn paper_world() -> World {
    paper_world_on(PhysicsEngine::default())
}

/// [`paper_world`] on engine `engine`.
pub(super) fn paper_world_on(engine: PhysicsEngine) -> World {
    scene_on(&config_on(engine))
}

/// The default world config on engine `engine`.
pub(super) fn config_on(engine: PhysicsEngine) -> WorldConfig {
    let mut cfg = WorldConfig::default();
    cfg.physics.engine = engine;
    cfg
}

/// VMAS `transport`'s time step (s): one physics step, no substeps.
pub(super) const VMAS_DT: f64 = 0.1;

/// The paper's scene at VMAS `transport`'s fidelity, for a like-for-like
/// comparison with its figure: dt = [`VMAS_DT`], one solver substep, no wheel
/// noise (VMAS has none; the robots, the box and the walls are the paper's).
pub(super) fn vmas_world_on(engine: PhysicsEngine) -> World {
    let mut cfg = config_on(engine);
    cfg.physics.dt = VMAS_DT;
    cfg.physics.solver_iterations = 1;
    cfg.noise.actuator.enabled = false;
    scene_on(&cfg)
}

/// 3 robots around the nest and one box, on world config `cfg`.
pub(super) fn scene_on(cfg: &WorldConfig) -> World {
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
pub(super) fn drive(w: &mut World, rng: &mut forage_sim::noise::SimRng) {
    for i in 0..w.n_robots() {
        let v = rng.random_range(0.05..0.3);
        let om = rng.random_range(-1.5..1.5);
        w.set_command(RobotId(i), v, om);
    }
}

/// Seconds for `n_steps` physics steps of `w` under random commands (new ones
/// every macro step's worth of 40 steps).
pub(super) fn time_physics(
    w: &mut World,
    rng: &mut forage_sim::noise::SimRng,
    n_steps: usize,
) -> f64 {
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
pub(super) fn vmas_robot_seconds(engine: PhysicsEngine, rep: u64, n_steps: usize) -> f64 {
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

/// Run `f` on a fresh rayon pool of `threads` threads (0 = one per CPU).
pub(super) fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(threads).build() {
        Ok(pool) => pool.install(f),
        // A pool cannot be built only when the OS refuses threads: measure on
        // the global pool rather than not at all.
        Err(_) => f(),
    }
}

/// The episode driver used by the benches: a first-generation CMA-ES candidate
/// (`init` plus N(0, 0.1²) on every parameter), so the formation really moves.
pub(super) fn bench_driver() -> MlpDriver {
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
pub(super) fn bench_env() -> Foraging {
    bench_env_on(PhysicsEngine::default())
}

/// The paper's setting on engine `engine`.
pub(super) fn bench_env_on(engine: PhysicsEngine) -> Foraging {
    let mut cfg = crate::config::Config::default();
    cfg.world.physics.engine = engine;
    Foraging::new(&cfg.world, &cfg.swarm, &cfg.task).expect("the default config is valid")
}
