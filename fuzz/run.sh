#!/usr/bin/env bash
# Run every fuzz target (or those named in $TARGETS) for SECONDS each
# (default 30) with cargo-fuzz / libFuzzer, starting from the seeds below.
#
#   fuzz/run.sh 600                 # ten minutes each
#   TARGETS=fll_read fuzz/run.sh 60
#
# Works on the stable toolchain: cargo-fuzz passes -Z flags to rustc, which
# stable accepts with RUSTC_BOOTSTRAP=1 (measured: rustc 1.95, cargo-fuzz 0.13).
# No sanitizer (-s none: the crates are safe Rust, and ASan needs nightly's
# runtime); debug assertions and overflow checks on (-a), optimised (-O).
# Installs cargo-fuzz if it is missing (a few minutes). A crash leaves its
# input in fuzz/artifacts/<target>/ and fails the script.
set -euo pipefail
cd "$(dirname "$0")"
secs="${1:-30}"
export RUSTC_BOOTSTRAP=1
if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked --version 0.13.2
fi
targets="${TARGETS:-fll_read config_toml policy_json}"
# Seeds: the shipped rule base and scenario, a small policy file.
mkdir -p corpus/fll_read corpus/config_toml corpus/policy_json
cp ../rules/paper.fll corpus/fll_read/paper.fll
cp ../configs/paper.toml corpus/config_toml/paper.toml
cp seeds/policy_json/small.json corpus/policy_json/small.json
mkdir -p logs
for t in $targets; do
    echo "== fuzz target $t, ${secs} s"
    # -timeout: one input taking 10 s is a hang; -rss_limit_mb: unbounded
    # allocation is a failure; -max_len: room for the 7 kB paper.fll seed.
    if ! cargo fuzz run -O -a -s none "$t" "corpus/$t" -- \
        -max_total_time="$secs" -max_len=16384 -timeout=10 -rss_limit_mb=2048 \
        -print_final_stats=1 >"logs/$t.log" 2>&1; then
        tail -n 60 "logs/$t.log" >&2
        echo "fuzz target $t failed: the input is in fuzz/artifacts/$t/" >&2
        exit 1
    fi
    grep -E "^(Done|stat::number_of_executed_units|stat::peak_rss_mb|stat::new_units_added)|cov:" "logs/$t.log" | tail -n 5 || true
done
