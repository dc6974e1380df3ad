"""Shared fixtures: the repository root and the `forage` binary the CLI tests run."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[3]


@pytest.fixture(scope="session")
def root() -> pathlib.Path:
    return ROOT


@pytest.fixture(scope="session")
def forage_bin() -> str:
    """`$FORAGE_BIN`, else `$CARGO_TARGET_DIR/release/forage`, else `target/release/forage`."""
    cands = []
    if os.environ.get("FORAGE_BIN"):
        cands.append(pathlib.Path(os.environ["FORAGE_BIN"]))
    if os.environ.get("CARGO_TARGET_DIR"):
        cands.append(pathlib.Path(os.environ["CARGO_TARGET_DIR"]) / "release" / "forage")
    cands.append(ROOT / "target" / "release" / "forage")
    for c in cands:
        if c.is_file():
            return str(c)
    pytest.fail(f"no forage binary at {[str(c) for c in cands]}: run `cargo build --release` first")


def run_cli(forage_bin, *args, cwd=ROOT):
    """Run the CLI, failing the test with its stderr if it exits non-zero."""
    p = subprocess.run([forage_bin, *args], cwd=cwd, capture_output=True, text=True)
    if p.returncode != 0:
        pytest.fail(f"forage {' '.join(args)} exited {p.returncode}:\n{p.stderr}")
    return p
