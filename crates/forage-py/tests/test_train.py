"""forage.train: the Rust trainers from Python, through the forage binary."""
import json

import numpy as np
import pytest

import forage

TINY = dict(engine="fast", steps=20, iterations=2, episodes=2, hidden=[8],
            validate_every=2, validate_episodes=2, finalists=1, final_episodes=2)


def test_train_returns_the_run_folders_best_policy(tmp_path, forage_bin):
    p = forage.train(tmp_path / "run", binary=forage_bin, progress=False, **TINY)
    assert isinstance(p, forage.Policy)
    assert p.sizes == [6, 8, 3]
    best = json.loads((tmp_path / "run" / "best.json").read_text())
    assert np.array_equal(p.params, np.array(best["params"]))
    assert (tmp_path / "run" / "log.csv").is_file()
    # The same seed, the same policy: the binary's own reproducibility.
    q = forage.train(tmp_path / "again", binary=forage_bin, progress=False, **TINY)
    assert np.array_equal(p.params, q.params)
    # A finished run resumes to itself.
    r = forage.train(tmp_path / "run", binary=forage_bin, progress=False, resume=True, **TINY)
    assert np.array_equal(p.params, r.params)


def test_train_end_to_end_and_bad_options(tmp_path, forage_bin):
    p = forage.train(tmp_path / "e2e", binary=forage_bin, progress=False,
                     controller="end-to-end", **TINY)
    assert p.sizes == [19, 8, 2] and p.metadata["controller"] == "end-to-end"
    assert p.act(np.zeros(19)).shape == (2,)
    with pytest.raises(forage.ForageError, match="expected \\(n, 19\\)"):
        p.act(np.zeros(6))
    with pytest.raises(RuntimeError, match="--no-such-flag"):
        forage.train(tmp_path / "bad", binary=forage_bin, progress=False, no_such_flag=3)


def test_a_missing_binary_says_how_to_get_one(tmp_path, monkeypatch):
    monkeypatch.delenv("FORAGE_BIN", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))
    monkeypatch.chdir(tmp_path)
    with pytest.raises(FileNotFoundError, match="cargo install"):
        forage.train(tmp_path / "run", progress=False)


def test_ctrl_c_leaves_a_run_that_resumes_to_the_same_policy(tmp_path, forage_bin):
    """Ctrl-C in a terminal signals the whole foreground group: Python and the trainer."""
    import os
    import signal
    import subprocess
    import sys
    import time

    opts = dict(TINY, iterations=400, validate_every=20)
    code = (
        "import forage, sys\n"
        f"forage.train(sys.argv[1], binary={forage_bin!r}, progress=False, **{opts!r})\n"
    )
    run = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-c", code, str(run)], stderr=subprocess.PIPE,
                             text=True, start_new_session=True)
    deadline = time.time() + 60
    while not (run / "checkpoint.json").exists() and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)
    os.killpg(child.pid, signal.SIGINT)
    _, err = child.communicate(timeout=60)
    if child.returncode == 0:
        pytest.skip("the run finished before the interrupt: the machine is faster than this test assumes")
    assert "KeyboardInterrupt" in err and "resume=True" in err, err
    assert not (run / "best.json").exists() or (run / "checkpoint.json").exists()
    resumed = forage.train(run, binary=forage_bin, progress=False, resume=True, **opts)
    whole = forage.train(tmp_path / "whole", binary=forage_bin, progress=False, **opts)
    assert np.array_equal(resumed.params, whole.params)
