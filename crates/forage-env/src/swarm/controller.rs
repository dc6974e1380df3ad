//! The microscopic controller: one fuzzy rule base bound to a robot's sensors and
//! wheels. Inputs are the LiDAR zones (left, front, right) and the distance and
//! bearing of the robot's target; outputs are (vtrans, vrot).
use serde::{Deserialize, Serialize};

use crate::error::EnvError;

use super::zones::Zones;
use crate::fuzzy::{Compiled, CompiledScratch, Engine};

/// The rule base shipped with forage (`rules/paper.fll`), compiled in so the
/// defaults work from any directory.
pub const PAPER_RULES: &str = include_str!("../../../../rules/paper.fll");

/// Input and output variable names a controller rule base must define.
pub const INPUTS: [&str; 5] = ["left", "front", "right", "dist", "ang"];
/// Output variable names, in the order `command` returns them.
pub const OUTPUTS: [&str; 2] = ["vtrans", "vrot"];

/// A rule base with its variables resolved to indices, compiled for evaluation
/// (same outputs as the interpreter, bit for bit), plus evaluation buffers.
#[derive(Clone, Debug)]
pub struct Controller {
    engine: Engine,
    compiled: Compiled,
    scratch: CompiledScratch,
    input_idx: [usize; 5],
    output_idx: [usize; 2],
    inputs: Vec<f64>,
    outputs: Vec<f64>,
}

impl Controller {
    /// Bind an engine; it must have the inputs `left front right dist ang` and the
    /// outputs `vtrans vrot` (any extra variables are left at 0).
    pub fn new(engine: Engine) -> Result<Controller, EnvError> {
        engine
            .check_ready()
            .map_err(|e| EnvError::Invalid(e.to_string()))?;
        let mut input_idx = [0; 5];
        for (slot, name) in input_idx.iter_mut().zip(INPUTS) {
            *slot = engine.input_index(name).ok_or_else(|| {
                EnvError::Invalid(format!("rule base has no input variable `{name}` (a controller needs inputs {INPUTS:?})"))
            })?;
        }
        let mut output_idx = [0; 2];
        for (slot, name) in output_idx.iter_mut().zip(OUTPUTS) {
            *slot = engine.output_index(name).ok_or_else(|| {
                EnvError::Invalid(format!("rule base has no output variable `{name}` (a controller needs outputs {OUTPUTS:?})"))
            })?;
        }
        let compiled = engine.compile();
        let scratch = compiled.scratch();
        let inputs = vec![0.0; engine.n_inputs()];
        let outputs = vec![0.0; engine.n_outputs()];
        Ok(Controller {
            engine,
            compiled,
            scratch,
            input_idx,
            output_idx,
            inputs,
            outputs,
        })
    }

    /// Parse FLL text (`origin` names it in errors) and bind it.
    pub fn from_fll(text: &str, origin: &str) -> Result<Controller, EnvError> {
        let engine = Engine::from_fll(text).map_err(|e| EnvError::Rules {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        // Checked here as well as in `new` so the message is "file: not a usable
        // rule base: …" rather than a controller binding error.
        engine.check_ready().map_err(|e| EnvError::Rules {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        Controller::new(engine).map_err(|e| e.context(format!("{origin}: not a robot controller")))
    }

    /// The paper's controller (`rules/paper.fll`).
    pub fn paper() -> Controller {
        Controller::from_fll(PAPER_RULES, "rules/paper.fll")
            .expect("the shipped rules/paper.fll is tested to parse")
    }

    /// The bound engine.
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// (vtrans m/s, vrot rad/s) for the given zones and target distance (m) and
    /// bearing (rad, CCW-positive, 0 = straight ahead). Non-finite outputs (a rule
    /// base whose default is `nan`) are treated as 0 so the robot stops.
    pub fn command(&mut self, zones: Zones, dist: f64, ang: f64) -> (f64, f64) {
        let vals = [zones.left, zones.front, zones.right, dist, ang];
        for (&i, v) in self.input_idx.iter().zip(vals) {
            self.inputs[i] = v;
        }
        self.compiled
            .process(&mut self.scratch, &self.inputs, &mut self.outputs);
        let out = |i: usize| {
            let v = self.outputs[i];
            if v.is_finite() {
                v
            } else {
                0.0
            }
        };
        (out(self.output_idx[0]), out(self.output_idx[1]))
    }
}

/// `[swarm] controller`: what drives each robot. Under the first two the
/// policy moves the formation and only the microscopic layer changes, which
/// isolates the fuzzy rules' own contribution; the third has no formation
/// (issue #35). The reward, equation (7), is the same for all.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LowerLayer {
    /// The paper's: the TSK rule base (`swarm.rules`) on the LiDAR zones and the
    /// slot's distance and bearing, avoiding obstacles (the hybrid controller).
    #[default]
    Fuzzy,
    /// A plain go-to-point law on the slot's distance and bearing, blind to the
    /// LiDAR (no obstacle avoidance): [`go_to_point`].
    GoToPoint,
    /// No formation and no rules: every robot's wheels from one shared network
    /// on its own sensing (`swarm/end_to_end.rs`); the policy file is that network.
    EndToEnd,
}

impl LowerLayer {
    /// The config / flag name.
    pub fn name(self) -> &'static str {
        match self {
            LowerLayer::Fuzzy => "fuzzy",
            LowerLayer::GoToPoint => "go-to-point",
            LowerLayer::EndToEnd => "end-to-end",
        }
    }
}

/// The go-to-point law's limits: the paper rule base's output ranges
/// (`vtrans` 0..0.3 m/s, `vrot` ±1.5 rad/s), so both layers command the same
/// speeds at most.
pub const GO_TO_POINT_VMAX: f64 = 0.3;
/// See [`GO_TO_POINT_VMAX`].
pub const GO_TO_POINT_WMAX: f64 = 1.5;
/// Within this distance (m) of its slot the robot slows in proportion.
pub const GO_TO_POINT_SLOW: f64 = 0.3;

/// (vtrans m/s, vrot rad/s) toward a target at `dist` (m) and bearing `ang`
/// (rad): turn toward it at 2 rad/s per rad of bearing, drive at full speed
/// scaled by how well the robot faces it (none beyond ±90°), slowing within
/// [`GO_TO_POINT_SLOW`] of it. Never reverses, as the rule base never does.
pub fn go_to_point(dist: f64, ang: f64) -> (f64, f64) {
    let vr = (2.0 * ang).clamp(-GO_TO_POINT_WMAX, GO_TO_POINT_WMAX);
    let vt = GO_TO_POINT_VMAX * (dist / GO_TO_POINT_SLOW).min(1.0) * ang.cos().max(0.0);
    (vt, vr)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn go_to_point_turns_toward_the_target_never_reverses_and_stops_on_it() {
        for ang in [-3.0, -1.0, -0.2, 0.0, 0.2, 1.0, 3.0] {
            for dist in [0.0, 0.1, 0.3, 2.0] {
                let (vt, vr) = go_to_point(dist, ang);
                assert!((0.0..=GO_TO_POINT_VMAX).contains(&vt), "{dist} {ang}: {vt}");
                assert!(vr.abs() <= GO_TO_POINT_WMAX);
                assert!(vr == 0.0 || vr.signum() == ang.signum(), "turns away");
                if ang.abs() >= std::f64::consts::FRAC_PI_2 || dist == 0.0 {
                    assert_eq!(vt, 0.0, "{dist} {ang}: drives while facing away or on it");
                }
            }
        }
        assert_eq!(go_to_point(2.0, 0.0), (GO_TO_POINT_VMAX, 0.0));
        assert!(go_to_point(0.15, 0.0).0 < GO_TO_POINT_VMAX);
    }

    #[test]
    fn the_lower_layer_reads_from_config_by_name() {
        #[derive(Deserialize)]
        struct T {
            controller: LowerLayer,
        }
        let t: T = toml::from_str("controller = \"go-to-point\"").unwrap();
        assert_eq!(t.controller, LowerLayer::GoToPoint);
        assert_eq!(LowerLayer::GoToPoint.name(), "go-to-point");
        assert_eq!(LowerLayer::default(), LowerLayer::Fuzzy);
        assert!(toml::from_str::<T>("controller = \"neural\"").is_err());
    }
}
