"""ForagingVectorEnv: Gymnasium's vector conventions, equality with N single envs
(through gymnasium's own SyncVectorEnv) in every autoreset mode, thread-count
independence, and bad input."""
import csv

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import forage
from forage.vector import ForagingVectorEnv
from conftest import run_cli

MODES = [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP, AutoresetMode.DISABLED]


def test_vector_spaces_and_metadata():
    v = ForagingVectorEnv(4, autoreset_mode="next_step", max_steps=5)
    single = forage.ForagingEnv()
    assert v.single_observation_space == single.observation_space
    assert v.single_action_space == single.action_space
    assert v.observation_space.shape == (4, 6) and v.action_space.shape == (4, 3)
    assert v.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, info = v.reset(seed=0)
    assert obs in v.observation_space
    assert list(info["episode_seed"]) == [0, 1, 2, 3]
    obs, rew, term, trunc, info = v.step(v.action_space.sample())
    assert obs in v.observation_space
    assert rew.shape == (4,) and rew.dtype == np.float64
    assert term.dtype == np.bool_ and trunc.dtype == np.bool_


def test_make_vec_with_the_vector_entry_point():
    v = gym.make_vec("forage/Foraging-v0", num_envs=3, vectorization_mode="vector_entry_point",
                     autoreset_mode="same_step", max_steps=4)
    assert isinstance(v, ForagingVectorEnv) and v.num_envs == 3


def test_autoreset_mode_defaults_to_gymnasiums_next_step():
    v = ForagingVectorEnv(2, max_steps=3)
    assert v.autoreset_mode == AutoresetMode.NEXT_STEP
    assert v.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    with pytest.raises(ValueError, match="autoreset_mode"):
        ForagingVectorEnv(2, autoreset_mode="sometimes")


def compare_with_sync(mode, steps, n=5, max_steps=6, threads=0):
    """Drive ForagingVectorEnv and gymnasium's SyncVectorEnv of ForagingEnvs with the
    same random actions; every output must be identical."""
    ours = ForagingVectorEnv(n, autoreset_mode=mode, max_steps=max_steps, threads=threads)
    ref = SyncVectorEnv([lambda: forage.ForagingEnv(max_steps=max_steps)] * n, autoreset_mode=mode)
    o1, _ = ours.reset(seed=40)
    o2, _ = ref.reset(seed=40)
    np.testing.assert_array_equal(o1, o2)
    rng = np.random.default_rng(0)
    ends = 0
    for t in range(steps):
        a = rng.uniform(-1.2, 1.2, size=(n, 3))
        r1 = ours.step(a)
        r2 = ref.step(a)
        for x, y in zip(r1[:4], r2[:4]):
            np.testing.assert_array_equal(x, y, err_msg=f"step {t}")
        i1, i2 = r1[4], r2[4]
        if "episode_stats" in i2:
            np.testing.assert_array_equal(i1["_episode_stats"], i2["_episode_stats"])
            for k in i2["episode_stats"]:
                if not k.startswith("_"):
                    m = i2["_episode_stats"]
                    np.testing.assert_array_equal(i1["episode_stats"][k][m], i2["episode_stats"][k][m], err_msg=k)
        if mode == AutoresetMode.SAME_STEP and "final_obs" in i2:
            for k in np.flatnonzero(i2["_final_obs"]):
                np.testing.assert_array_equal(i1["final_obs"][k], i2["final_obs"][k])
        done = r1[2] | r1[3]
        ends += int(done.sum())
        if mode == AutoresetMode.DISABLED and done.any():
            o1, _ = ours.reset(options={"reset_mask": done.copy()})
            o2, _ = ref.reset(options={"reset_mask": done.copy()})
            np.testing.assert_array_equal(o1, o2)
    assert ends >= n, "the test must cross episode ends"
    return ends


@pytest.mark.parametrize("mode", MODES, ids=lambda m: m.value)
def test_equals_n_single_envs(mode):
    compare_with_sync(mode, steps=15)


def test_results_do_not_depend_on_threads():
    runs = []
    for threads in (1, 2, 3):
        v = ForagingVectorEnv(6, autoreset_mode="next_step", max_steps=4, threads=threads)
        obs, _ = v.reset(seed=9)
        rng = np.random.default_rng(1)
        trace = [obs]
        for _ in range(10):
            trace.append(v.step(rng.uniform(-1, 1, size=(6, 3)))[0])
        runs.append(np.array(trace))
    np.testing.assert_array_equal(runs[0], runs[1])
    np.testing.assert_array_equal(runs[0], runs[2])


def test_copy_false_returns_the_buffer():
    v = ForagingVectorEnv(2, autoreset_mode="next_step", copy=False)
    o, _ = v.reset(seed=0)
    o2, *_ = v.step(np.zeros((2, 3)))
    assert o is o2


def test_bad_vector_input_raises():
    v = ForagingVectorEnv(3, autoreset_mode="disabled", max_steps=2)
    with pytest.raises(forage.ForageError, match="before reset"):
        v.step(np.zeros((3, 3)))
    v.reset(seed=0)
    with pytest.raises(forage.ForageError, match=r"actions have shape \[3, 2\]: expected \(3, 3\)"):
        v.step(np.zeros((3, 2)))
    a = np.zeros((3, 3))
    a[2, 1] = np.nan
    with pytest.raises(forage.ForageError, match=r"actions\[2\]\[1\] = NaN"):
        v.step(a)
    v.step(np.zeros((3, 3)))
    v.step(np.zeros((3, 3)))
    with pytest.raises(forage.ForageError, match="env 0 has ended and autoreset is disabled"):
        v.step(np.zeros((3, 3)))
    with pytest.raises(forage.ForageError, match="num_envs = 0"):
        ForagingVectorEnv(0, autoreset_mode="next_step")
    with pytest.raises(forage.ForageError, match="num_envs = 100000: expected 1 to 65536"):
        ForagingVectorEnv(100_000, autoreset_mode="next_step")
    with pytest.raises(forage.ForageError, match=r"threads = 5000: expected 0 \(one per core\) to 1024"):
        ForagingVectorEnv(2, autoreset_mode="next_step", threads=5000)
    with pytest.warns(UserWarning, match=r"reset options \['mask'\] ignored: this env's options are 'reset_mask'"):
        v.reset(seed=0, options={"mask": np.ones(3, dtype=bool)})


def test_same_episodes_as_forage_eval(forage_bin, root, tmp_path):
    """The vector env, all episodes in one batch, reproduces `forage eval
    --episodes-csv` exactly (the single env is compared with it in test_env.py)."""
    out = tmp_path / "eps.csv"
    run_cli(forage_bin, "eval", "--episodes", "6", "--seed", "5", "--episodes-csv", str(out))
    rows = list(csv.DictReader(out.open()))
    seeds = [int(r["seed"]) for r in rows]
    assert seeds == forage.eval_seeds(5, 6)
    policy = forage.Policy.load(root / "policies" / "paper.json")
    v = ForagingVectorEnv(6, autoreset_mode="next_step", threads=2)
    obs, _ = v.reset(seed=seeds)
    stats = [None] * 6
    live = np.ones(6, dtype=bool)
    while live.any():
        obs, _, term, trunc, info = v.step(policy.act(obs))
        for i in np.flatnonzero(live & (term | trunc)):
            stats[i] = {k: info["episode_stats"][k][i] for k in info["episode_stats"] if not k.startswith("_")}
        live &= ~(term | trunc)
    for s, row in zip(stats, rows):
        assert s["seed"] == int(row["seed"])
        assert s["steps"] == int(row["steps"])
        assert bool(s["success"]) == (row["success"] == "true")
        assert s["final_distance_cm"] == float(row["final_distance_cm"])
        assert s["return"] == float(row["return"])
    assert len({s["steps"] for s in stats}) > 1, "want episodes of different lengths in one batch"


def test_gymnasium_vector_wrappers_accept_it():
    """Gymnasium ships no checker for vector envs; its own vector wrappers are the
    next best check of the VectorEnv contract (spaces, infos, autoreset metadata).
    RecordEpisodeStatistics must count the same returns as the env's own stats."""
    from gymnasium.wrappers.vector import ClipAction, NormalizeObservation, RecordEpisodeStatistics

    v = RecordEpisodeStatistics(NormalizeObservation(ClipAction(
        ForagingVectorEnv(3, autoreset_mode="next_step", max_steps=4))))
    obs, _ = v.reset(seed=2)
    assert obs.shape == (3, 6)
    rng = np.random.default_rng(3)
    seen = 0
    for _ in range(5):
        obs, rew, term, trunc, info = v.step(rng.uniform(-2, 2, size=(3, 3)))
        if "episode" in info:
            m = info["_episode"]
            np.testing.assert_allclose(info["episode"]["r"][m], info["episode_stats"]["return"][m])
            assert list(info["episode"]["l"][m]) == [4] * int(m.sum())
            seen += int(m.sum())
    assert seen == 3
