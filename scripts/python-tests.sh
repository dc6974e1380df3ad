#!/usr/bin/env bash
# The Python package's tests (issue #19): a venv of its own (python3 -m venv), the
# pinned tools from the package registry, the package installed by pip from
# crates/forage-py (maturin builds the extension in the release profile into the
# workspace's target dir, so it reuses what `cargo test --release` compiled),
# then pytest. The CLI tests run the `forage`
# binary that `cargo build --release` / `cargo test --release` leave there.
set -euo pipefail
cd "$(dirname "$0")/.."
TARGET="${CARGO_TARGET_DIR:-target}"
VENV="${FORAGE_VENV:-$TARGET/py-venv}"
if [ ! -x "$VENV/bin/python" ]; then
    python3 -m venv "$VENV"
fi
"$VENV/bin/python" -m pip install -q --disable-pip-version-check -r crates/forage-py/requirements-test.txt
# The extension's own lints, against this venv's Python.
PYO3_PYTHON="$VENV/bin/python" cargo clippy --release -p forage-py --all-targets -- -D warnings
# Install exactly as the README tells a user to: `pip install ./crates/forage-py`
# builds the wheel through maturin's PEP 517 backend (pyproject.toml, release
# profile, the workspace's target dir) in an isolated build env, whose maturin
# PIP_CONSTRAINT pins to the tested version. tests/test_package.py checks that
# pytest imports this wheel and not the source tree.
PIP_CONSTRAINT="$PWD/crates/forage-py/requirements-test.txt" \
    "$VENV/bin/python" -m pip install -q --disable-pip-version-check ./crates/forage-py
[ -x "$TARGET/release/forage" ] || cargo build --release --bin forage
FORAGE_BIN="$TARGET/release/forage" "$VENV/bin/python" -m pytest crates/forage-py/tests -q "$@"
