"""The torch-free training examples run end to end (a tiny budget) and write forage
JSON whose held-out figures `forage eval` reproduces."""
import csv
import subprocess
import sys

import numpy as np

import forage
from conftest import ROOT, run_cli


def test_es_train_writes_policies_forage_eval_runs(forage_bin, tmp_path):
    out = tmp_path / "es"
    p = subprocess.run(
        [sys.executable, str(ROOT / "crates/forage-py/examples/es_train.py"), "--out", str(out),
         "--generations", "2", "--population", "4", "--episodes", "1", "--steps", "20",
         "--heldout", "3", "--every", "1", "--engine", "fast", "--threads", "1"],
        capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    start, final = forage.Policy.load(out / "start.json"), forage.Policy.load(out / "policy.json")
    assert start.n_params == final.n_params == 6 * 16 + 16 + 16 * 3 + 3
    # Two generations of Adam moved the mean.
    assert not np.array_equal(start.params, final.params)
    assert final.metadata["generation"] == 2
    log = list(csv.DictReader((out / "log.csv").open()))
    assert [r["generation"] for r in log] == ["0", "1", "1", "2", "2"]
    # The last held-out line is the final policy on the seeds of `forage eval --seed 1000003`.
    eps = tmp_path / "eps.csv"
    run_cli(forage_bin, "eval", "--policy", str(out / "policy.json"), "--steps", "20", "--engine", "fast",
            "--episodes", "3", "--seed", "1000003", "--episodes-csv", str(eps))
    rets = [float(r["return"]) for r in csv.DictReader(eps.open())]
    assert float(log[-1]["heldout_return"]) == np.mean(rets)


def test_pycma_recipe_trains_and_its_validation_is_forage_evals(forage_bin, tmp_path):
    out = tmp_path / "pycma"
    p = subprocess.run(
        [sys.executable, str(ROOT / "crates/forage-py/examples/pycma_sepcma.py"), "--out", str(out),
         "--max-sim-steps", "600", "--popsize", "4", "--episodes", "1", "--steps", "20", "--hidden", "8",
         "--validate-every", "2", "--validate-episodes", "3", "--finalists", "2", "--final-episodes", "3",
         "--threads", "1"],
        capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    log = list(csv.DictReader((out / "log.csv").open()))
    # 4 candidates x 1 episode x 20 steps a generation, 3 x 20 more a validation: the
    # budget of 600 is spent after generation 6 (80, 220, 300, 440, 520, 660).
    assert [int(r["sim_steps"]) for r in log] == [80, 220, 300, 440, 520, 660]
    best, mean = forage.Policy.load(out / "best.json"), forage.Policy.load(out / "mean.json")
    assert best.sizes == mean.sizes == [6, 8, 3] and best.activations == ["tanh"] * 2
    assert mean.metadata["generation"] == 6
    # The shipped mean is one of the two best validated (success, then return), and
    # its validation and final figures are its own on those episodes (forage eval
    # agrees): validation is `forage eval --seed 7921`'s (seed 1 x 7919 + 2), the
    # finalists' re-scoring `--seed 7922`'s.
    v, f = best.metadata["validation"], best.metadata["final"]
    vals = sorted(((float(r["val_success"]), float(r["val_return"])) for r in log if r["val_return"]),
                  reverse=True)
    assert (v["success"], v["return"]) in vals[:2] and f["episodes"] == 3
    for seed, want in (("7921", v["return"]), ("7922", f["return"])):
        eps = tmp_path / f"eps{seed}.csv"
        run_cli(forage_bin, "eval", "--policy", str(out / "best.json"), "--steps", "20", "--engine", "fast",
                "--episodes", "3", "--seed", seed, "--episodes-csv", str(eps))
        rows = list(csv.DictReader(eps.open()))
        assert np.mean([float(r["return"]) for r in rows]) == want
