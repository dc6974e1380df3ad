//! The Scenario trait carries a task that is not foraging through the same
//! episode runner and drivers, and policy files are checked against a
//! scenario's observation terms.
use forage_env::driver::{load_policy_or_shipped, Driver, MlpDriver, PAPER_POLICY_JSON};
use forage_env::episode::{run_episode, run_many};
use forage_env::observation::{self, ObsTerm};
use forage_env::policy::{Activation, Mlp, PolicyFile};
use forage_env::task::foraging::{observation_record, TERMS};
use forage_env::{Done, EnvError, Scenario};

/// A point on a line that must reach 0 within `limit` steps.
#[derive(Clone)]
struct Line {
    x: f64,
    steps: usize,
    limit: usize,
    ret: f64,
}

const LINE_TERMS: &[ObsTerm<Line>] = &[ObsTerm {
    name: "x",
    unit: "m",
    doc: "where the point is",
    how: "x",
    bounds: |_| (-10.0, 10.0),
    compute: |l| l.x,
}];

impl Scenario for Line {
    type Config = usize;
    type Info = (usize, f64);
    type Trace = ();

    fn make(limit: &usize) -> Result<Line, EnvError> {
        Ok(Line {
            x: 0.0,
            steps: 0,
            limit: *limit,
            ret: 0.0,
        })
    }
    fn terms(&self) -> &'static [ObsTerm<Line>] {
        LINE_TERMS
    }
    fn act_dim(&self) -> usize {
        1
    }
    fn reset(&mut self, seed: u64) {
        self.x = (seed % 7) as f64 + 1.0;
        self.steps = 0;
        self.ret = 0.0;
    }
    fn act(&mut self, action: &[f64]) {
        self.x += action[0].clamp(-1.0, 1.0);
        self.steps += 1;
    }
    fn reward(&mut self) -> f64 {
        let r = -self.x.abs();
        self.ret += r;
        r
    }
    fn done(&self) -> Done {
        let home = self.x.abs() < 1e-9;
        Done {
            terminated: home,
            truncated: !home && self.steps >= self.limit,
        }
    }
    fn info(&self) -> (usize, f64) {
        (self.steps, self.ret)
    }
}

/// Steps toward 0.
#[derive(Clone)]
struct Home;

impl Driver<Line> for Home {
    fn act(&mut self, _: &Line, obs: &[f64], action: &mut [f64]) {
        action[0] = -obs[0].signum() * obs[0].abs().min(1.0);
    }
}

#[test]
fn a_second_scenario_runs_through_the_same_runner() {
    let env = Line::make(&20).unwrap();
    assert_eq!(env.obs_dim(), 1);
    assert_eq!(env.observation_bounds(), (vec![-10.0], vec![10.0]));
    // Seed 2 starts at 3: three steps home, rewards -2, -1, 0.
    let mut e = env.clone();
    assert_eq!(run_episode(&mut e, &mut Home, 2, None), (3, -3.0));
    let infos = run_many(&env, &Home, &[0, 2, 6]);
    assert_eq!(infos, vec![(1, 0.0), (3, -3.0), (7, -21.0)]);
    // Too few steps: truncated at the limit.
    let mut short = Line::make(&2).unwrap();
    assert_eq!(run_episode(&mut short, &mut Home, 6, None).0, 2);
    // The learned-policy driver drives it too (a 1-in, 1-out network of
    // zeros: it stands still until the limit).
    let mlp = Mlp::with_activations(&[1, 1], &[Activation::Linear]).unwrap();
    let file = PolicyFile::new(&mlp, None, serde_json::json!({})).with_observation_terms(&["x"]);
    let mut d = MlpDriver::for_terms(&file, LINE_TERMS, 1, "the line").unwrap();
    assert_eq!(run_episode(&mut env.clone(), &mut d, 2, None).0, 20);
}

#[test]
fn the_shipped_policy_loads_as_the_six_terms() {
    let f = PolicyFile::from_json(PAPER_POLICY_JSON, "paper.json".as_ref()).unwrap();
    assert_eq!(
        f.observation_terms().unwrap(),
        None,
        "shipped files stay as they are"
    );
    MlpDriver::from_file(&f).unwrap();
    // ... and does not fit a scenario with other terms.
    let e = MlpDriver::for_terms(&f, LINE_TERMS, 3, "the line").unwrap_err();
    assert!(e.to_string().contains("trained on the observation"), "{e}");
}

#[test]
fn a_policy_recorded_with_other_terms_is_refused_when_loaded() {
    let base = PolicyFile::from_json(PAPER_POLICY_JSON, "paper.json".as_ref()).unwrap();
    // Written by training: the scenario's record; it loads.
    let mut ok = base.clone();
    ok.metadata["observation"] = observation_record();
    MlpDriver::from_file(&ok).unwrap();
    // Same size, other terms (two swapped): a clear error, not a silent mismatch.
    let mut names = observation::names(TERMS);
    names.swap(0, 2);
    let swapped = base.with_observation_terms(&names);
    let e = MlpDriver::from_file(&swapped).unwrap_err().to_string();
    assert!(
        e.contains("goal_dist, box_angle, box_dist") && e.contains("entry 0"),
        "{e}"
    );
    // From a file: the error names it.
    let dir = std::env::temp_dir().join(format!("forage-env-terms-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("swapped.json");
    swapped.save(&path).unwrap();
    let e = load_policy_or_shipped(Some(&path)).unwrap_err().to_string();
    assert!(e.contains("swapped.json") && e.contains("retrain"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}
