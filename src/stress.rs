//! Long random driving (`forage sim --stress`): robots and boxes in the arena,
//! random wheel commands, and after every physics step a check of the state —
//! every number finite, every body inside the arena, no body through a wall or
//! another body beyond a small tolerance, every body's kinetic energy bounded.
//!
//! The checks use only the world's public API (poses, velocities, sizes,
//! masses), so they hold any world engine to the same rules.
use std::fmt;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::sim::{BoxId, Pose, RobotId, World, WorldConfig};

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct StressOptions {
    /// Physics steps to run.
    pub steps: u64,
    /// Robots in the arena.
    pub robots: usize,
    /// Boxes in the arena (the config's size and mass).
    pub boxes: usize,
    /// Seed of the placement, the commands and the world's noise.
    pub seed: u64,
    /// Overlap allowed between two bodies or a body and a wall (m). rapier's
    /// contacts are soft: bodies overlap a little (its slop is 0.5 mm here) and
    /// more under sustained pushing, and are pushed apart over the next steps.
    /// 10 mm is a tenth of a robot's radius: far from "through", while a 5 mm
    /// limit was reached after 3.1 million random steps (docs/RELIABILITY.md).
    pub penetration_tolerance: f64,
    /// A body's kinetic energy (translation and spin) may reach this many times
    /// ½·m·v² at the robots' top wheel speed v. Nothing drives a body faster
    /// than a robot, so a body above a few times it gained energy from nowhere.
    pub energy_factor: f64,
    /// Mean time a random wheel command is held (s) before the next is drawn.
    pub hold_seconds: f64,
}

impl Default for StressOptions {
    fn default() -> Self {
        StressOptions {
            steps: 100_000,
            robots: 10,
            boxes: 3,
            seed: 1,
            penetration_tolerance: 0.01,
            energy_factor: 4.0,
            hold_seconds: 1.0,
        }
    }
}

/// A body of the stress world, as violations name it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// Robot `i` (0-based).
    Robot(usize),
    /// Box `i` (0-based).
    Box(usize),
}

impl fmt::Display for Body {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Body::Robot(i) => write!(f, "robot {i}"),
            Body::Box(i) => write!(f, "box {i}"),
        }
    }
}

/// The first broken rule: its step, the body and what is wrong.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("step {step}: {body}: {what}")]
pub struct Violation {
    /// Physics step (1-based: the state after that many steps; 0 = the start).
    pub step: u64,
    /// The body concerned (the first of two for a pair).
    pub body: Body,
    /// What is wrong, with the numbers.
    pub what: String,
}

/// What a run saw (the worst values of every checked quantity).
#[derive(Clone, Debug, PartialEq)]
pub struct StressReport {
    /// Physics steps run and checked.
    pub steps: u64,
    /// Simulated seconds.
    pub sim_seconds: f64,
    /// Deepest overlap seen (m) and where, e.g. "robot 2 / box 0".
    pub max_penetration: (f64, String),
    /// Largest kinetic energy of one body over its bound (the limit is 1).
    pub max_energy_ratio: (f64, Body),
    /// Fastest body speed seen (m/s).
    pub max_speed: f64,
    /// Steps in which at least two bodies (or a body and a wall) touched.
    pub contact_steps: u64,
}

/// A robot's or box's state in one step, in plain numbers.
#[derive(Clone, Copy, Debug)]
struct State {
    body: Body,
    x: f64,
    y: f64,
    theta: f64,
    vx: f64,
    vy: f64,
    omega: f64,
    mass: f64,
    /// Moment of inertia about the centre (kg·m²).
    inertia: f64,
    /// Disc radius, or half the side of a square.
    half: f64,
    square: bool,
}

impl State {
    /// `body` at pose `p` with velocity `(vx, vy, omega)`; a box is the square one.
    fn new(
        body: Body,
        p: Pose,
        (vx, vy, omega): (f64, f64, f64),
        mass: f64,
        inertia: f64,
        half: f64,
    ) -> State {
        State {
            body,
            x: p.x,
            y: p.y,
            theta: p.theta,
            vx,
            vy,
            omega,
            mass,
            inertia,
            half,
            square: matches!(body, Body::Box(_)),
        }
    }
}

/// Build the world: walls, `robots` robots and `boxes` boxes at random
/// non-overlapping poses, seeded by `seed`.
pub fn stress_world(cfg: &WorldConfig, o: &StressOptions) -> Result<World, String> {
    let mut world = World::try_new(cfg).map_err(|e| e.to_string())?;
    world.reseed(o.seed);
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed);
    let (hw, hh) = (cfg.arena.width / 2.0, cfg.arena.height / 2.0);
    let r = cfg.robot.radius;
    let s = cfg.boxes.size;
    // Bounding circles with a gap, so no two bodies start in contact.
    let mut placed: Vec<(f64, f64, f64)> = Vec::new();
    let mut place = |rng: &mut ChaCha8Rng, radius: f64| -> Result<(f64, f64), String> {
        let gap = 0.02;
        for _ in 0..10_000 {
            let m = radius + gap;
            if m >= hw || m >= hh {
                break;
            }
            let (x, y) = (
                rng.random_range(-hw + m..hw - m),
                rng.random_range(-hh + m..hh - m),
            );
            if placed
                .iter()
                .all(|&(px, py, pr)| (x - px).hypot(y - py) > pr + radius + gap)
            {
                placed.push((x, y, radius));
                return Ok((x, y));
            }
        }
        Err(format!(
            "cannot place {} robots and {} boxes without overlap in a {} × {} m arena",
            o.robots, o.boxes, cfg.arena.width, cfg.arena.height
        ))
    };
    for _ in 0..o.boxes {
        let (x, y) = place(&mut rng, s * std::f64::consts::FRAC_1_SQRT_2)?;
        let th = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        world.add_box(Pose::new(x, y, th), s, cfg.boxes.mass);
    }
    for _ in 0..o.robots {
        let (x, y) = place(&mut rng, r)?;
        let th = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
        world.add_robot(Pose::new(x, y, th));
    }
    Ok(world)
}

/// Run the stress test on `cfg`'s world; `on_progress(steps_done)` is called
/// every 10,000 steps. Returns the report, or the first violation.
pub fn run_stress(
    cfg: &WorldConfig,
    o: &StressOptions,
    on_progress: &mut dyn FnMut(u64),
) -> Result<StressReport, StressError> {
    let mut world = stress_world(cfg, o).map_err(StressError::Setup)?;
    let mut rng = ChaCha8Rng::seed_from_u64(o.seed ^ 0x5eed_57e5_5000_0001);
    let vmax = cfg.robot.max_wheel_speed;
    let dt = world.dt();
    // Chance per step of drawing a new command: a mean hold of `hold_seconds`.
    let p_new = (dt / o.hold_seconds.max(dt)).clamp(0.0, 1.0);
    let mut rep = StressReport {
        steps: 0,
        sim_seconds: 0.0,
        max_penetration: (0.0, String::new()),
        max_energy_ratio: (0.0, Body::Robot(0)),
        max_speed: 0.0,
        contact_steps: 0,
    };
    let mut states = Vec::with_capacity(o.robots + o.boxes);
    check(&world, cfg, o, 0, &mut states, &mut rep)?;
    for step in 1..=o.steps {
        for i in 0..o.robots {
            if step == 1 || rng.random_bool(p_new) {
                let (vl, vr) = (
                    rng.random_range(-vmax..=vmax),
                    rng.random_range(-vmax..=vmax),
                );
                world.set_wheel_speeds(RobotId(i), vl, vr);
            }
        }
        world.step();
        check(&world, cfg, o, step, &mut states, &mut rep)?;
        rep.steps = step;
        if step % 10_000 == 0 {
            on_progress(step);
        }
    }
    rep.sim_seconds = world.time();
    Ok(rep)
}

/// Why a stress run stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum StressError {
    /// The world could not be built (config, or no room for the bodies).
    #[error("stress world: {0}")]
    Setup(String),
    /// A check failed.
    #[error("{0}")]
    Violation(Violation),
}

impl From<Violation> for StressError {
    fn from(v: Violation) -> StressError {
        StressError::Violation(v)
    }
}

/// Check one step's state; update the report's worst values.
fn check(
    world: &World,
    cfg: &WorldConfig,
    o: &StressOptions,
    step: u64,
    states: &mut Vec<State>,
    rep: &mut StressReport,
) -> Result<(), Violation> {
    let fail = |body: Body, what: String| Violation { step, body, what };
    states.clear();
    let r = cfg.robot.radius;
    for i in 0..world.n_robots() {
        let m = cfg.robot.mass;
        states.push(State::new(
            Body::Robot(i),
            world.robot_pose(RobotId(i)),
            world.robot_velocity(RobotId(i)),
            m,
            0.5 * m * r * r,
            r,
        ));
    }
    for i in 0..world.n_boxes() {
        let id = BoxId(i);
        let (m, s) = (world.box_mass(id), world.box_size(id));
        states.push(State::new(
            Body::Box(i),
            world.box_pose(id),
            world.box_velocity(id),
            m,
            m * s * s / 6.0,
            s / 2.0,
        ));
    }
    let (hw, hh) = (cfg.arena.width / 2.0, cfg.arena.height / 2.0);
    let vmax = cfg.robot.max_wheel_speed;
    let mut touching = false;
    let mut deepest = |depth: f64, what: &dyn Fn() -> String, rep: &mut StressReport| {
        if depth > 0.0 {
            touching = true;
        }
        if depth > rep.max_penetration.0 {
            rep.max_penetration = (depth, what());
        }
    };
    // A body deeper than the tolerance into a wall or another body fails the
    // step; `into_at` names what it is in and where (written only then).
    let too_deep = |depth: f64, body: Body, into_at: &dyn Fn() -> (String, String)| {
        if depth > o.penetration_tolerance {
            let (into, at) = into_at();
            return Err(fail(
                body,
                format!(
                    "{:.2} mm into {into} (tolerance {:.2} mm){at}",
                    1e3 * depth,
                    1e3 * o.penetration_tolerance
                ),
            ));
        }
        Ok(())
    };
    for st in states.iter() {
        let nums = [st.x, st.y, st.theta, st.vx, st.vy, st.omega];
        if nums.iter().any(|v| !v.is_finite()) {
            return Err(fail(
                st.body,
                format!(
                    "non-finite state: pose ({}, {}, {}), velocity ({}, {}, {})",
                    st.x, st.y, st.theta, st.vx, st.vy, st.omega
                ),
            ));
        }
        if st.x.abs() > hw || st.y.abs() > hh {
            return Err(fail(
                st.body,
                format!(
                    "centre ({:.4}, {:.4}) m is outside the {} × {} m arena",
                    st.x, st.y, cfg.arena.width, cfg.arena.height
                ),
            ));
        }
        // How far the body reaches past each wall's inner face.
        let (ex, ey) = if st.square {
            let (c, s) = (st.theta.cos().abs(), st.theta.sin().abs());
            (st.half * (c + s), st.half * (c + s))
        } else {
            (st.half, st.half)
        };
        let into_wall = (st.x.abs() + ex - hw).max(st.y.abs() + ey - hh);
        deepest(into_wall, &|| format!("{} / wall", st.body), rep);
        too_deep(into_wall, st.body, &|| {
            ("a wall".into(), format!(" at ({:.4}, {:.4}) m", st.x, st.y))
        })?;
        let speed = st.vx.hypot(st.vy);
        rep.max_speed = rep.max_speed.max(speed);
        let energy = 0.5 * st.mass * speed * speed + 0.5 * st.inertia * st.omega * st.omega;
        let bound = o.energy_factor * 0.5 * st.mass * vmax * vmax;
        let ratio = energy / bound;
        if ratio > rep.max_energy_ratio.0 {
            rep.max_energy_ratio = (ratio, st.body);
        }
        if ratio > 1.0 {
            return Err(fail(
                st.body,
                format!(
                    "kinetic energy {energy:.4} J exceeds its bound {bound:.4} J \
                     (speed {speed:.3} m/s, spin {:.3} rad/s)",
                    st.omega
                ),
            ));
        }
    }
    for (a_i, a) in states.iter().enumerate() {
        for b in &states[a_i + 1..] {
            let depth = overlap(a, b);
            deepest(depth, &|| format!("{} / {}", a.body, b.body), rep);
            too_deep(depth, a.body, &|| {
                let at = format!(": ({:.4}, {:.4}) and ({:.4}, {:.4}) m", a.x, a.y, b.x, b.y);
                (b.body.to_string(), at)
            })?;
        }
    }
    if touching {
        rep.contact_steps += 1;
    }
    Ok(())
}

/// Penetration depth of two bodies (m; ≤ 0 when apart).
fn overlap(a: &State, b: &State) -> f64 {
    match (a.square, b.square) {
        (false, false) => a.half + b.half - (a.x - b.x).hypot(a.y - b.y),
        (false, true) => disc_square(a, b),
        (true, false) => disc_square(b, a),
        (true, true) => square_square(a, b),
    }
}

/// Disc `d` against square `s`: the disc's radius minus the distance from its
/// centre to the square (plus the depth of the centre when it is inside).
fn disc_square(d: &State, s: &State) -> f64 {
    let (c, sn) = (s.theta.cos(), s.theta.sin());
    let (dx, dy) = (d.x - s.x, d.y - s.y);
    // The disc's centre in the square's frame.
    let (lx, ly) = (c * dx + sn * dy, -sn * dx + c * dy);
    let (qx, qy) = (lx.abs() - s.half, ly.abs() - s.half);
    let outside = qx.max(0.0).hypot(qy.max(0.0));
    let inside = qx.max(qy).min(0.0);
    d.half - (outside + inside)
}

/// Two squares: the smallest overlap of their projections on the four edge
/// normals (separating axis theorem), ≤ 0 when some axis separates them.
fn square_square(a: &State, b: &State) -> f64 {
    let axes = [
        (a.theta.cos(), a.theta.sin()),
        (-a.theta.sin(), a.theta.cos()),
        (b.theta.cos(), b.theta.sin()),
        (-b.theta.sin(), b.theta.cos()),
    ];
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    let reach = |s: &State, ax: (f64, f64)| {
        let (c, sn) = (s.theta.cos(), s.theta.sin());
        s.half * ((c * ax.0 + sn * ax.1).abs() + (-sn * ax.0 + c * ax.1).abs())
    };
    axes.iter()
        .map(|&ax| reach(a, ax) + reach(b, ax) - (dx * ax.0 + dy * ax.1).abs())
        .fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests;
