"""The torch-free training example runs end to end (a tiny budget) and writes forage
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
