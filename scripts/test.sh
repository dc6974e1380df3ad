#!/usr/bin/env bash
# All the tests: the Rust workspace's, then the Python package's.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo test --release
scripts/python-tests.sh
