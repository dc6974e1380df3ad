"""forage.fuzzy.Engine and forage.Policy: batch evaluation as the CLI does it, a
policy trained in Python saved in forage's JSON and accepted by `forage eval`."""
import csv
import json
import subprocess

import numpy as np
import pytest

import forage
from forage.fuzzy import Engine
from conftest import run_cli


def test_engine_matches_forage_fuzzy_eval(forage_bin, root):
    e = Engine.from_fll(root / "rules" / "paper.fll")
    assert e.inputs == ["left", "front", "right", "dist", "ang"] or set(e.inputs) == {"left", "front", "right", "dist", "ang"}
    rng = np.random.default_rng(0)
    lo = np.array([0.0, 0.0, 0.0, 0.0, -3.0])
    hi = np.array([4.0, 4.0, 4.0, 3.0, 3.0])
    x = rng.uniform(lo, hi, size=(50, len(e.inputs)))
    y = e.evaluate(x)
    assert y.shape == (50, len(e.outputs))
    text = ",".join(e.inputs) + "\n" + "\n".join(",".join(repr(float(v)) for v in row) for row in x) + "\n"
    p = subprocess.run([forage_bin, "fuzzy", "eval", "--rules", str(root / "rules" / "paper.fll")],
                       input=text, capture_output=True, text=True, check=True)
    rows = list(csv.DictReader(p.stdout.splitlines()))
    cli = np.array([[float(r[o]) for o in e.outputs] for r in rows])
    np.testing.assert_array_equal(y, cli)
    np.testing.assert_array_equal(e.evaluate(x[3]), y[3])


def test_engine_from_text_and_bad_input(tmp_path, root):
    text = (root / "rules" / "paper.fll").read_text()
    e = Engine.from_fll(text)
    assert "RuleBlock" in e.to_fll()
    with pytest.raises(forage.ForageError, match=r"nope\.fll"):
        Engine.from_fll(tmp_path / "nope.fll")
    with pytest.raises(forage.ForageError, match="line"):
        Engine.from_fll("InputVariable: x\n  range: 0 oops\n")
    x = np.zeros((2, len(e.inputs)))
    x[1, 3] = np.nan
    with pytest.raises(forage.ForageError, match=r"inputs\[1\]\[3\] \(dist\) = NaN"):
        e.evaluate(x)
    assert e.evaluate(x, allow_nan=True).shape == (2, 2)
    with pytest.raises(forage.ForageError, match="shape"):
        e.evaluate(np.zeros((2, 3)))


def test_policy_load_act_and_params(root):
    p = forage.Policy.load(root / "policies" / "paper.json")
    assert p.sizes == [6, 64, 64, 3] and p.n_params == 4803
    obs = np.random.default_rng(1).uniform(-1, 1, size=(5, 6))
    a = p.act(obs)
    assert a.shape == (5, 3)
    np.testing.assert_array_equal(p.act(obs[2]), a[2])
    q = p.with_params(p.params * 0.0)
    np.testing.assert_array_equal(q.act(obs), 0.0)
    with pytest.raises(forage.ForageError, match="params"):
        p.with_params(np.zeros(10))
    with pytest.raises(forage.ForageError, match="nope.json"):
        forage.Policy.load(root / "nope.json")


def test_policy_trained_in_python_runs_in_forage_eval(forage_bin, tmp_path):
    """A flat vector from Python, saved as forage JSON, is what `forage eval` runs:
    its episodes equal the Python rollouts of the same vector."""
    rng = np.random.default_rng(5)
    pol = forage.Policy(sizes=(6, 8, 3), seed=0).with_params(rng.normal(0, 0.5, size=forage.Policy(sizes=(6, 8, 3)).n_params))
    path = tmp_path / "mine.json"
    pol.save(path, metadata={"algorithm": "numpy-es", "note": "test"})
    assert json.loads(path.read_text())["metadata"]["algorithm"] == "numpy-es"
    back = forage.Policy.load(path)
    np.testing.assert_array_equal(back.params, pol.params)
    out = tmp_path / "eps.csv"
    run_cli(forage_bin, "eval", "--policy", str(path), "--episodes", "2", "--seed", "9",
            "--steps", "60", "--episodes-csv", str(out))
    rows = list(csv.DictReader(out.open()))
    env = forage.ForagingEnv(max_steps=60)
    for row in rows:
        obs, _ = env.reset(seed=int(row["seed"]))
        done = False
        while not done:
            obs, r, term, trunc, info = env.step(back.act(obs))
            done = term or trunc
        assert info["episode_stats"]["return"] == float(row["return"])
        assert info["episode_stats"]["final_distance_cm"] == float(row["final_distance_cm"])
        for k in ["clipped_steps", "in_u_steps", "in_u_homeward_steps", "approach_moves", "withheld_steps"]:
            assert info["episode_stats"][k] == int(row[k]), k
    with pytest.raises(forage.ForageError):
        forage.Policy(sizes=(6, 0, 3))
    with pytest.raises(forage.ForageError, match=r"params\[0\] = NaN"):
        forage.Policy(sizes=(6, 3), params=np.full(21, np.nan))


def test_sizes_that_cannot_be_allocated_raise():
    with pytest.raises(forage.ForageError, match=r"layer sizes \[6, 10000000, 3\]: more than 10000000 parameters"):
        forage.Policy(sizes=(6, 10**7, 3))
    with pytest.raises(forage.ForageError, match="more than 10000000 parameters"):
        forage.Policy(sizes=(6, 2**62, 2**62, 3))
    with pytest.raises(forage.ForageError, match="n = 1000000000000: at most 10000000 seeds"):
        forage.eval_seeds(1, 10**12)
    assert forage.eval_seeds(1, 3) == forage.eval_seeds(1, 5)[:3]
