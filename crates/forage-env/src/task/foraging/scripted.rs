//! The foraging scenario's scripted driver: a hand-written reference, no
//! learning, beside the scenario it drives (like a VMAS scenario's heuristic
//! policy). It reads the box and goal from the observation by term name.
use super::{observation::TERMS, Foraging};
use crate::driver::Driver;
use crate::observation::index_of;
use crate::swarm::wrap_angle;

/// Where the terms the baseline decodes sit in the observation.
const BOX_DIST: usize = index_of(TERMS, "box_dist");
/// See [`BOX_DIST`].
const BOX_ANGLE: usize = index_of(TERMS, "box_angle");
/// See [`BOX_DIST`].
const GOAL_ANGLE: usize = index_of(TERMS, "goal_angle");

/// The scripted baseline: a hand-written reference, no learning, the same code
/// for every swarm size, box and mass (all its distances follow from the
/// formation's slots, the robot radius and the box size).
///
/// It drives the formation like a unicycle in three phases:
/// - **approach**: circle the box, far enough that no robot touches it (closer
///   when a wall leaves less room), to the point behind it as seen from the
///   goal, with the U opened so its mouth takes the box in any orientation;
///   there turn to face the goal;
/// - **enter**: drive forward, steering so the box stays on the axis, until the
///   box is past the mouth;
/// - **push**: close the U to its smallest radius and move at the pace that
///   keeps the robots' slots half a box deep inside the box — the robots then
///   press on it, as fast as their traction allows — with the axis on the goal.
///
/// The push direction is the goal's where the U fits behind the box; a box
/// too near a wall for that is pushed off it along the direction nearest the
/// goal's that leaves the room. A box that leaves the U sends it back to the
/// approach.
///
/// Under `swarm.slots = "occlusion"` the robots take their own slots
/// (`swarm/occlusion.rs`) and the driver holds the formation still: the
/// baseline is then the occlusion rule alone.
#[derive(Clone, Debug, Default)]
pub struct ScriptedDriver {
    phase: Phase,
}

/// The baseline's phase (see [`ScriptedDriver`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Phase {
    #[default]
    Approach,
    Enter,
    Push,
}

impl ScriptedDriver {
    /// A fresh baseline driver.
    pub fn new() -> ScriptedDriver {
        ScriptedDriver::default()
    }
}

/// Mouth wider than the box's diagonal by this much while approaching (m).
const MOUTH_CLEARANCE: f64 = 0.06;

/// Free distance (m) from the centre of box `id` to the arena wall along the
/// world direction `angle`.
fn room_along(env: &Foraging, id: crate::sim::BoxId, angle: f64) -> f64 {
    let p = env.world.box_pose(id);
    let (ux, uy) = (angle.cos(), angle.sin());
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

/// Candidate push directions, as offsets (rad) from the box→goal direction:
/// straight at the goal first, then ever more to the side.
const PUSH_OFFSETS: [f64; 13] = [
    0.0, 0.26, -0.26, 0.52, -0.52, 0.79, -0.79, 1.05, -1.05, 1.31, -1.31, 1.57, -1.57,
];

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

/// The U's shape as the baseline needs it, in the formation frame (x along the
/// heading), for radius `c`: its inner row, which holds the box, and how much
/// deeper the rows behind it reach.
struct UShape {
    /// Inner-row slot directions (cos, sin) relative to the heading.
    dirs: Vec<(f64, f64)>,
    /// Angle of the edge slots from the heading (half the mouth's angle).
    edge: f64,
    /// How far the outer row stands outside the inner one (m; 0 for one row).
    depth: f64,
}

impl UShape {
    fn of(env: &Foraging) -> UShape {
        let f = &env.swarm.formation;
        let inner = f.rows.first().copied().unwrap_or(f.len());
        let dirs: Vec<_> = (0..inner)
            .map(|k| {
                let a = f.slot_angle(k) - f.pose.theta;
                (a.cos(), a.sin())
            })
            .collect();
        let edge = dirs
            .iter()
            .map(|d| d.1.atan2(d.0).abs())
            .fold(std::f64::consts::PI, f64::min);
        let depth = f.rows.len().saturating_sub(1) as f64 * f.row_spacing;
        UShape { dirs, edge, depth }
    }

    /// Radius at which the mouth (the gap between the edge robots) is `width`.
    fn radius_for_mouth(&self, width: f64, r: f64) -> f64 {
        (width + 2.0 * r) / (2.0 * self.edge.sin().max(1e-6))
    }

    /// Where the box's centre sits (x, formation frame) when a box of side `s`
    /// on the axis rests against the robots in their slots at radius `c`.
    fn hold(&self, c: f64, r: f64, s: f64) -> f64 {
        self.dirs
            .iter()
            .filter_map(|&(dx, dy)| {
                let (x, y) = (c * dx, c * dy);
                let lateral = (y.abs() - s / 2.0).max(0.0);
                // Robots beside the box (flanking it) do not hold it back.
                (lateral < r / 2.0).then(|| x + (r * r - lateral * lateral).sqrt() + s / 2.0)
            })
            .fold(-c + r + s / 2.0, f64::max)
    }
}

impl Driver for ScriptedDriver {
    fn reset(&mut self) {
        self.phase = Phase::Approach;
    }

    fn act(&mut self, env: &Foraging, obs: &[f64], action: &mut [f64]) {
        if !env.swarm_cfg.slots.is_formation() {
            action.fill(0.0);
            return;
        }
        let pi = std::f64::consts::PI;
        let cfg = env.world.config();
        let l = cfg.arena.width.max(cfg.arena.height);
        let fc = &env.swarm_cfg.formation;
        let c = env.swarm.formation.radius;
        let r = cfg.robot.radius;
        let s = cfg.boxes.size;
        let shape = UShape::of(env);
        // Box and goal direction in the formation frame, decoded from the observation.
        let (d, a) = (obs[BOX_DIST] * l, obs[BOX_ANGLE] * pi);
        let b = (d * a.cos(), d * a.sin());
        let g_goal = obs[GOAL_ANGLE] * pi;
        let closed = fc.radius_min;
        // A U whose edge robots reach past the held box's centre encloses it;
        // a pair side by side behind the box does not, and never opens.
        let hold_closed = shape.hold(closed, r, s);
        let encloses = closed * shape.edge.cos() > hold_closed;
        // Open: the mouth takes the box's diagonal; closed: the smallest U.
        // The open U must still fit between the box and the nearest wall.
        let wall = env.current_box().map_or(f64::INFINITY, |id| {
            let p = env.world.box_pose(id);
            let a = &cfg.arena;
            (a.width / 2.0 - p.x.abs()).min(a.height / 2.0 - p.y.abs())
        });
        let c_open = if encloses {
            shape
                .radius_for_mouth(s * std::f64::consts::SQRT_2 + MOUTH_CLEARANCE, r)
                .min(wall - r - 0.05 - shape.depth)
                .clamp(closed, fc.radius_max)
        } else {
            closed
        };
        let hold = shape.hold(c, r, s);
        // Front of the region where the box is held: the mouth, or the hold
        // point for a U that does not enclose the box.
        let front = (c * shape.edge.cos()).max(hold);
        let lateral = (c * shape.edge.sin() - r).max(s / 2.0);
        let held =
            |margin: f64| b.1.abs() < lateral + margin && b.0 < front + margin && b.0 > hold - 0.25;
        // How far the open U reaches behind its centre, and the room it needs
        // behind the box to stand clear of it (box diagonal + 0.1 m ahead of the
        // U's front) without a robot at a wall.
        let back = shape.dirs.iter().map(|d| -c_open * d.0).fold(0.0, f64::max) + shape.depth;
        let front_open = (c_open * shape.edge.cos()).max(shape.hold(c_open, r, s));
        let stand = front_open + s * std::f64::consts::FRAC_1_SQRT_2 + 0.1;
        // The closest orbit on which no robot of the open U touches the box.
        let clear = s * std::f64::consts::FRAC_1_SQRT_2 + r + c_open + shape.depth + 0.05;
        let needed = clear.max(stand) + back + r + 0.1;
        // Push toward the goal where the U fits behind the box; otherwise the
        // direction nearest to it that has the room (the box near a wall is
        // first pushed off it), or failing all, the roomiest.
        let room_at = |off: f64| {
            env.current_box().map_or(f64::INFINITY, |id| {
                let p = env.world.box_pose(id);
                let (gx, gy) = env.goal();
                room_along(env, id, (p.y - gy).atan2(p.x - gx) + off)
            })
        };
        let offset = PUSH_OFFSETS
            .iter()
            .copied()
            .find(|&o| room_at(o) >= needed)
            .unwrap_or_else(|| {
                PUSH_OFFSETS
                    .iter()
                    .copied()
                    .max_by(|&a, &b| room_at(a).total_cmp(&room_at(b)))
                    .unwrap_or(0.0)
            });
        let room = room_at(offset);
        // The push direction in the formation frame (the box→goal direction
        // turned by `offset`; room_at measures behind the box, hence the same sign).
        let g = wrap_angle(g_goal + offset);
        let u = (g.cos(), g.sin());
        // Ahead of the U (or in it) and between its edge robots' lines.
        let on_axis = b.1.abs() < lateral + 0.05 && b.0 > hold - 0.25;
        // Close the U once the box is past the closed U's mouth (with room for
        // its diagonal) or against the robots.
        let push_at = if encloses {
            (closed * shape.edge.cos() - s * std::f64::consts::FRAC_1_SQRT_2)
                .max(shape.hold(c_open, r, s) + 0.05)
        } else {
            hold_closed + 0.05
        };
        self.phase = match self.phase {
            Phase::Enter if !(on_axis && g.abs() < 1.2) => Phase::Approach,
            Phase::Enter if b.0 < push_at => Phase::Push,
            Phase::Push if !(held(0.1) && g.abs() < 1.2) => Phase::Approach,
            p => p,
        };
        let (v, w, c_target) = match self.phase {
            Phase::Push => {
                // Keep the slots half a box deep inside the box: the robots press
                // on it as hard as their traction allows, the formation waits for
                // robots held back by a heavy box, and never runs so far ahead
                // that the robots go round the box instead of pushing it.
                let ahead = b.0 - (hold - s / 2.0);
                let v = (ahead / 0.1).clamp(0.0, 1.0) * g.cos().max(0.0);
                let w = (1.5 * g + 3.0 * b.1).clamp(-1.0, 1.0);
                (v, w, fc.radius_min)
            }
            Phase::Enter => {
                let w = (1.5 * g + 3.0 * b.1).clamp(-1.0, 1.0);
                (if g.abs() < 0.5 { 0.6 } else { 0.2 }, w, c_open)
            }
            Phase::Approach => {
                // Circle the box far enough that no robot touches it (half-diagonal
                // + robot + open radius + 0.3 m): a touched box is pushed away and
                // chased. Near a wall, come in closer so the U still fits behind it.
                let orbit = (clear + 0.25).min(room - back - r - 0.1).max(stand);
                // Orbit toward the point behind the box (as seen from the goal), at
                // most `step` rad of the orbit at a time, so the formation never
                // cuts across the box.
                let p = (-b.0, -b.1); // formation centre relative to the box
                let behind = (-u.0, -u.1); // direction from the box away from the goal
                let psi = wrap_angle(p.1.atan2(p.0) - behind.1.atan2(behind.0));
                let step = 0.7;
                let aim = behind.1.atan2(behind.0) + psi - psi.clamp(-step, step);
                let target = (b.0 + orbit * aim.cos(), b.1 + orbit * aim.sin());
                let near_goal_point = psi.abs() < 0.2 && (p.0.hypot(p.1) - orbit).abs() < 0.12;
                let (v, w) = if near_goal_point {
                    // Behind the box: turn to face the goal, then go in.
                    if g.abs() < 0.15 {
                        self.phase = Phase::Enter;
                    }
                    (0.0, (2.0 * g).clamp(-1.0, 1.0))
                } else {
                    steer_to(target)
                };
                (v, w, c_open)
            }
        };
        let scale_step = fc.max_scale_rate * env.task.macro_step;
        action[0] = v;
        action[1] = wrap_angle(w).clamp(-1.0, 1.0);
        action[2] = ((c_target - c) / scale_step.max(1e-9)).clamp(-1.0, 1.0);
    }
}
