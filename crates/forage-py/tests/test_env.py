"""ForagingEnv: Gymnasium's checker, the scenario keywords, rendering, bad input,
and the same trajectories as `forage eval`."""
import csv
import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import forage
from conftest import read_png, run_cli


def test_check_env_passes():
    check_env(forage.ForagingEnv(max_steps=30), skip_render_check=True)


def test_check_env_passes_with_render():
    check_env(forage.ForagingEnv(max_steps=10, render_mode="rgb_array", render_width=120))


def test_registered_with_gymnasium():
    env = gym.make("forage/Foraging-v0", robots=4, max_steps=5)
    obs, info = env.reset(seed=3)
    assert obs.shape == (6,) and obs.dtype == np.float64
    assert len(env.unwrapped.state()["robots"]) == 4


def test_spaces_have_the_rust_bounds():
    env = forage.ForagingEnv()
    assert env.action_space.shape == (3,)
    np.testing.assert_array_equal(env.action_space.low, -1.0)
    np.testing.assert_array_equal(env.action_space.high, 1.0)
    assert env.observation_space.shape == (6,)
    np.testing.assert_allclose(env.observation_space.high[[0, 2]], math.sqrt(2))
    np.testing.assert_array_equal(env.observation_space.low, [0, -1, 0, -1, -1, -1])
    # One name per entry, from the same term table as the trace's obs_* columns.
    assert env.scenario.observation_names == [
        "box_dist", "box_angle", "goal_dist", "goal_angle", "rotation", "scale"
    ]


def test_episode_truncates_with_stats_in_info():
    env = forage.ForagingEnv(max_steps=7)
    obs, info = env.reset(seed=11)
    assert info["episode_seed"] == 11
    ret = 0.0
    for k in range(7):
        obs, r, term, trunc, info = env.step(np.zeros(3))
        ret += r
        assert forage.REWARD_CASES[info["reward_case"]] in forage.REWARD_CASES
        assert (term or trunc) == (k == 6), k
    s = info["episode_stats"]
    assert s["steps"] == 7 and s["seed"] == 11 and not s["success"]
    assert s["return"] == pytest.approx(ret)
    assert s["approach_steps"] + s["push_steps"] + s["other_steps"] + s["goal_steps"] == 7
    # Zero actions are never at a limit; the behaviour counts stay within the steps.
    assert s["clipped_steps"] == 0
    assert 0 <= s["in_u_homeward_steps"] <= s["in_u_steps"] <= 7
    assert s["withheld_steps"] <= s["approach_moves"] <= 7
    assert (s["reached_box_step"] == -1) == math.isnan(s["first_touch_deg"])
    # The safety measures are there; robots leaving the nest side by side may
    # touch, but never for longer than the episode's pairs could.
    assert s["robot_contacts"] >= 0 and 0.0 <= s["robot_contact_s"] <= 7 * 3
    assert s["wall_contacts"] >= 0 and 0.0 <= s["wall_contact_s"] <= 7 * 3
    assert s["min_wall_gap_m"] > 0.0 and s["peak_speed_near_mps"] >= 0.0
    with pytest.raises(forage.ForageError, match="after the episode ended"):
        env.step(np.zeros(3))


def test_unseeded_reset_follows_the_seed_chain():
    env = forage.ForagingEnv(max_steps=3)
    env.reset(seed=5)
    _, info = env.reset()
    assert info["episode_seed"] == forage.next_episode_seed(5)


def test_render_rgb_array():
    env = forage.ForagingEnv(render_mode="rgb_array", render_width=200)
    env.reset(seed=1)
    for _ in range(3):
        env.step(np.array([1.0, 0.0, 0.0]))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[1] == 200 and frame.shape[2] == 3
    # Arena, nest, robots and box in several colours, not a blank image.
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10


def test_render_is_the_cli_renderers_frame(forage_bin, root, tmp_path):
    """rgb_array is the picture `forage render` draws of the same episode at the same
    step, pixel for pixel, except the CLI's caption in the top-left corner."""
    run_cli(forage_bin, "render", "--policy", "policies/paper.json", "--steps", "20", "--seed", "1",
            "--snapshots", "1", "--no-gif", "--out", str(tmp_path))
    snaps = sorted(tmp_path.glob("snapshot_*.png"))
    assert [p.name for p in snaps] == ["snapshot_020.png"]
    cli = read_png(snaps[0])
    env = forage.ForagingEnv(max_steps=20, render_mode="rgb_array", render_width=cli.shape[1])
    policy = forage.Policy.load(root / "policies" / "paper.json")
    obs, _ = env.reset(seed=forage.eval_seeds(1, 1)[0])
    for _ in range(20):
        obs, *_ = env.step(policy.act(obs))
    frame = env.render()
    assert frame.shape == cli.shape
    differ = (frame != cli).any(axis=2)
    ys, xs = np.nonzero(differ)
    # The caption (one line of text) is the only difference.
    assert differ.any() and ys.max() < 30 and xs.max() < 300, (ys.max(), xs.max())
    np.testing.assert_array_equal(frame[30:], cli[30:])


def test_config_path_dict_and_overrides_agree(root):
    a = forage.ForagingEnv(config=root / "configs" / "paper.toml")
    b = forage.ForagingEnv(config={"task": {"max_steps": 700}})
    c = forage.ForagingEnv()
    assert a.scenario.to_toml() == b.scenario.to_toml() == c.scenario.to_toml()
    d = forage.ForagingEnv(robots=5, box_mass=2.0, box_size=0.3, boxes=2, max_steps=50)
    t = d.scenario.to_toml()
    assert "robots = 5" in t and "mass = 2.0" in t and "max_steps = 50" in t and "boxes = 2" in t
    d.reset(seed=0)
    s = d.state()
    assert len(s["robots"]) == 5 and len(s["boxes"]) == 2


# --- bad input: a Python exception with the Rust message, never a crash -------------

def test_wrong_action_shape_raises():
    env = forage.ForagingEnv()
    env.reset(seed=0)
    with pytest.raises(forage.ForageError, match=r"action has shape \[2\]: expected \(3,\)"):
        env.step(np.zeros(2))
    with pytest.raises(forage.ForageError, match="shape"):
        env.step(np.zeros((1, 3)))


def test_nan_action_raises():
    env = forage.ForagingEnv()
    env.reset(seed=0)
    with pytest.raises(forage.ForageError, match=r"action\[1\] = NaN: expected a finite number"):
        env.step(np.array([0.0, np.nan, 0.0]))
    with pytest.raises(forage.ForageError, match="inf"):
        env.step(np.array([np.inf, 0.0, 0.0]))
    # The env is still usable.
    env.step(np.zeros(3))


def test_step_before_reset_raises():
    with pytest.raises(forage.ForageError, match="before reset"):
        forage.ForagingEnv().step(np.zeros(3))


def test_unknown_config_key_raises(tmp_path):
    with pytest.raises(forage.ForageError, match="unknown field `robot`"):
        forage.ForagingEnv(config={"swarm": {"robot": 3}})
    p = tmp_path / "bad.toml"
    p.write_text("[task]\nmax_step = 5\n")
    with pytest.raises(forage.ForageError, match=r"(?s)bad\.toml: invalid config: .*line 2, column 1.*unknown field `max_step`"):
        forage.ForagingEnv(config=p)


def test_impossible_values_raise():
    with pytest.raises(forage.ForageError, match="box-mass: 500 kg is not a sensible box mass"):
        forage.ForagingEnv(box_mass=500)
    with pytest.raises(forage.ForageError, match="robots: 2.5 is not a whole number"):
        forage.ForagingEnv(robots=2.5)
    with pytest.raises(forage.ForageError, match="swarm.robots = 0"):
        forage.ForagingEnv(config={"swarm": {"robots": 0}})
    with pytest.raises(forage.ForageError, match="engine"):
        forage.ForagingEnv(engine="bullet")


def test_missing_config_and_rules_files_raise(tmp_path):
    with pytest.raises(forage.ForageError, match="cannot read config `.*nope.toml`: No such file"):
        forage.ForagingEnv(config=tmp_path / "nope.toml")
    with pytest.raises(forage.ForageError, match="swarm.rules: cannot read `.*nope.fll`: No such file"):
        forage.ForagingEnv(rules=str(tmp_path / "nope.fll"))


# --- the same trajectories as the CLI ---------------------------------------------

def rollout(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    while True:
        obs, r, term, trunc, info = env.step(policy.act(obs))
        if term or trunc:
            return info["episode_stats"]


def test_same_episodes_as_forage_eval(forage_bin, root, tmp_path):
    """`forage eval --episodes-csv` and a Python loop over ForagingEnv + Policy agree
    exactly on every episode's steps, outcome, final distance and return (successes
    and truncated episodes both: 300 steps is about the shipped policy's median)."""
    out = tmp_path / "eps.csv"
    run_cli(forage_bin, "eval", "--episodes", "8", "--seed", "3", "--threads", "1",
            "--steps", "300", "--episodes-csv", str(out))
    rows = list(csv.DictReader(out.open()))
    assert [int(r["seed"]) for r in rows] == forage.eval_seeds(3, 8)
    assert any(int(r["steps"]) == 300 for r in rows), "want a truncated episode among these seeds"
    assert any(r["success"] == "true" for r in rows), "want a success among these seeds"
    env = forage.ForagingEnv(max_steps=300)
    policy = forage.Policy.load(root / "policies" / "paper.json")
    for row in rows:
        s = rollout(env, policy, int(row["seed"]))
        assert s["steps"] == int(row["steps"])
        assert s["success"] == (row["success"] == "true")
        assert s["delivered"] == int(row["delivered"])
        # Both print the shortest repr that round-trips, so equality is exact.
        assert s["final_distance_cm"] == float(row["final_distance_cm"])
        assert s["return"] == float(row["return"])
        assert s["push_steps"] == int(row["push_steps"])


def test_reset_options():
    env = forage.ForagingEnv(max_steps=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.reset(seed=1, options={})
        env.reset(seed=1, options=None)
    with pytest.warns(UserWarning, match=r"reset options \['sed'\] ignored"):
        obs, info = env.reset(seed=2, options={"sed": 7})
    assert info["episode_seed"] == 2
    with pytest.raises(TypeError, match="options must be a dict"):
        env.reset(seed=1, options=[("seed", 1)])


def test_config_dict_shapes_are_checked():
    # serde would read a list as the table's fields in order; refuse it.
    with pytest.raises(forage.ForageError, match=r"config: task must be a table \(a dict\), not a list"):
        forage.ForagingEnv(config={"task": [1]})
    with pytest.raises(forage.ForageError, match=r"config: world\.boxes must be a table \(a dict\), not a number"):
        forage.ForagingEnv(config={"world": {"boxes": 3}})
    with pytest.raises(forage.ForageError, match="config: Out of range float values"):
        forage.ForagingEnv(config={"world": {"boxes": {"mass": float("nan")}}})
    with pytest.raises(forage.ForageError, match="config: object .* is not a number"):
        forage.ForagingEnv(config={"task": {"max_steps": object()}})
    # numpy scalars are numbers; lists where the config has lists are fine.
    env = forage.ForagingEnv(config={"task": {"max_steps": np.int64(9)}, "world": {"boxes": {"mass": np.float32(1.5)}}})
    assert env.scenario.max_steps == 9 and "mass = 1.5" in env.scenario.to_toml()


BAD_CALLS = {
    "eval_seeds n too large": lambda: forage.eval_seeds(1, 10**12),
    "policy too large": lambda: forage.Policy(sizes=(6, 10**7, 10**7, 3)),
    "policy size overflow": lambda: forage.Policy(sizes=(6, 2**62, 2**62, 3)),
    "render too wide": lambda: _rendered(forage.ForagingEnv(render_mode="rgb_array", render_width=100_000)),
    "render zero width": lambda: _rendered(forage.ForagingEnv(render_mode="rgb_array", render_width=0)),
    "negative seed": lambda: forage.ForagingEnv().reset(seed=-1),
    "seed above 64 bits": lambda: forage.ForagingEnv().reset(seed=2**64),
    "action of strings": lambda: _stepped(forage.ForagingEnv(), ["a", "b", "c"]),
    "action None": lambda: _stepped(forage.ForagingEnv(), None),
    "robots 1e30": lambda: forage.ForagingEnv(robots=1e30),
    "engine empty": lambda: forage.ForagingEnv(engine=""),
    "rules a directory": lambda: forage.ForagingEnv(rules="/"),
    "policy file a directory": lambda: forage.Policy.load("/"),
}


def _rendered(env):
    env.reset(seed=0)
    return env.render()


def _stepped(env, a):
    env.reset(seed=0)
    return env.step(a)


@pytest.mark.parametrize("name", list(BAD_CALLS))
def test_bad_calls_raise_exceptions_not_panics(name):
    """Each raises an ordinary exception: a Rust panic would be pyo3's PanicException
    (a BaseException, so it escapes pytest.raises(Exception)), and an allocation of
    an absurd size would abort the interpreter."""
    with pytest.raises(Exception) as e:
        BAD_CALLS[name]()
    assert type(e.value).__name__ != "PanicException"


def test_the_lower_layer_is_a_keyword():
    env = forage.ForagingEnv(controller="go-to-point", max_steps=3)
    assert env.scenario.controller == "go-to-point"
    assert forage.ForagingEnv().scenario.controller == "fuzzy"
    env.reset(seed=1)
    env.step(np.array([1.0, 0.0, 0.0]))
    with pytest.raises(forage.ForageError, match="controller = \"neural\""):
        forage.ForagingEnv(controller="neural")
    with pytest.raises(ValueError, match="ForagingParallelEnv"):
        forage.ForagingEnv(controller="end-to-end")
