//! Formation drivers: whatever turns an observation into the formation's action
//! (v_tras, v_rot, v_sca) ∈ [−1, 1]³. The learned policy is one; the scripted
//! baseline — a hand-written reference, no learning — is another.
use crate::error::EnvError;
use crate::policy::{Mlp, ObsNorm, PolicyFile};
use crate::swarm::wrap_angle;
use crate::task::foraging::{Foraging, ACT_DIM, OBS_DIM};

/// Something that drives the formation.
pub trait Driver {
    /// Called at every episode start.
    fn reset(&mut self) {}
    /// The action for the current observation (`env` is there for drivers that
    /// need the config, e.g. the baseline's geometry).
    fn act(&mut self, env: &Foraging, obs: &[f64], action: &mut [f64]);
}

/// A learned MLP policy (with its optional observation normalisation).
#[derive(Clone, Debug)]
pub struct MlpDriver {
    /// The network.
    pub mlp: Mlp,
    /// Observation normalisation applied before the network, if any.
    pub obs_norm: Option<ObsNorm>,
    buf: [f64; OBS_DIM],
}

impl MlpDriver {
    /// Wrap a network (input 6, output 3).
    pub fn new(mlp: Mlp, obs_norm: Option<ObsNorm>) -> Result<MlpDriver, EnvError> {
        if mlp.input_dim() != OBS_DIM || mlp.output_dim() != ACT_DIM {
            return Err(EnvError::Invalid(format!(
                "policy network is {:?}: the foraging task needs {OBS_DIM} inputs and {ACT_DIM} outputs",
                mlp.sizes()
            )));
        }
        Ok(MlpDriver {
            mlp,
            obs_norm,
            buf: [0.0; OBS_DIM],
        })
    }

    /// Load a policy file.
    pub fn load(path: &std::path::Path) -> Result<MlpDriver, EnvError> {
        let f = PolicyFile::load(path)?;
        let mlp = f.mlp()?;
        MlpDriver::new(mlp, f.obs_norm.clone())
    }
}

impl Driver for MlpDriver {
    fn act(&mut self, _env: &Foraging, obs: &[f64], action: &mut [f64]) {
        match &self.obs_norm {
            Some(n) => {
                n.apply(obs, &mut self.buf);
                self.mlp.forward(&self.buf, action);
            }
            None => self.mlp.forward(obs, action),
        }
    }
}

/// The scripted baseline: drive the formation like a unicycle to a waypoint
/// behind the box (as seen from the goal), circling the box far enough that no
/// robot touches it (closer when a wall leaves less room), turn to face the goal,
/// then drive forward with the box in the U, steering so the box stays on the
/// formation's axis and the axis points at the goal. The formation is kept at
/// its smallest radius throughout.
#[derive(Clone, Debug, Default)]
pub struct ScriptedDriver {
    pushing: bool,
}

impl ScriptedDriver {
    /// A fresh baseline driver.
    pub fn new() -> ScriptedDriver {
        ScriptedDriver::default()
    }
}

/// Free distance (m) from box `id` to the arena wall along the direction pointing
/// away from the goal (where the formation must stand to push).
fn room_behind(env: &Foraging, id: crate::sim::BoxId) -> f64 {
    let p = env.world.box_pose(id);
    let g = env.goal();
    let (dx, dy) = (p.x - g.0, p.y - g.1);
    let n = dx.hypot(dy).max(1e-9);
    let (ux, uy) = (dx / n, dy / n);
    let a = &env.world.config().arena;
    let ray = |pos: f64, dir: f64, half: f64| {
        if dir.abs() < 1e-12 {
            f64::INFINITY
        } else {
            ((half * dir.signum()) - pos) / dir
        }
    };
    ray(p.x, ux, a.width / 2.0).min(ray(p.y, uy, a.height / 2.0))
}

/// Unicycle steering toward a point `p` in the formation frame: (v, w) in [−1, 1].
fn steer_to(p: (f64, f64)) -> (f64, f64) {
    let e = p.1.atan2(p.0);
    let d = p.0.hypot(p.1);
    let w = (2.0 * e).clamp(-1.0, 1.0);
    let v = if e.abs() < 0.6 {
        (d / 0.3).min(1.0) * e.cos()
    } else {
        0.0
    };
    (v, w)
}

impl Driver for ScriptedDriver {
    fn reset(&mut self) {
        self.pushing = false;
    }

    fn act(&mut self, env: &Foraging, obs: &[f64], action: &mut [f64]) {
        let pi = std::f64::consts::PI;
        let cfg = env.world.config();
        let l = cfg.arena.width.max(cfg.arena.height);
        let c = env.swarm.formation.radius;
        let r = cfg.robot.radius;
        let s = cfg.boxes.size;
        // Box and goal direction in the formation frame, decoded from the observation.
        let (d, a) = (obs[0] * l, obs[1] * pi);
        let b = (d * a.cos(), d * a.sin());
        let g = obs[3] * pi;
        let u = (g.cos(), g.sin());
        // Circle the box far enough that no robot touches it (half-diagonal + robot
        // + 0.3 m): a touched box is pushed away and chased. Near a wall, come in
        // closer so the formation still fits behind it.
        let room = env
            .current_box()
            .map_or(f64::INFINITY, |id| room_behind(env, id));
        let orbit = (s * std::f64::consts::FRAC_1_SQRT_2 + r + c + 0.3)
            .min(room - c - r - 0.05)
            .max(s / 2.0 + r + 0.05);
        // The box is ahead of the back robot and between the side robots.
        let in_u = b.0 > -c && b.0 < orbit + 0.15 && b.1.abs() < c;
        if self.pushing && !(in_u && g.abs() < 1.2) {
            self.pushing = false;
        }
        let (v, w) = if self.pushing {
            // Aim the axis at the goal and keep the box centred laterally.
            let w = (1.5 * g + 3.0 * b.1).clamp(-1.0, 1.0);
            let v = if g.abs() < 0.5 { 1.0 } else { 0.3 };
            (v, w)
        } else {
            // Orbit the box at radius `orbit` toward the point behind it (as seen
            // from the goal), at most `step` rad of the orbit at a time, so the
            // formation never cuts across the box.
            let p = (-b.0, -b.1); // formation centre relative to the box
            let behind = (-u.0, -u.1); // direction from the box away from the goal
            let psi = wrap_angle(p.1.atan2(p.0) - behind.1.atan2(behind.0));
            let step = 0.7;
            let aim = behind.1.atan2(behind.0) + psi - psi.clamp(-step, step);
            let target = (b.0 + orbit * aim.cos(), b.1 + orbit * aim.sin());
            let near_goal_point = psi.abs() < 0.2 && (p.0.hypot(p.1) - orbit).abs() < 0.12;
            if near_goal_point {
                // Behind the box: turn to face the goal, then start the push.
                if g.abs() < 0.15 {
                    self.pushing = true;
                }
                (0.0, (2.0 * g).clamp(-1.0, 1.0))
            } else {
                steer_to(target)
            }
        };
        action[0] = v;
        action[1] = wrap_angle(w).clamp(-1.0, 1.0);
        action[2] = -1.0;
    }
}
