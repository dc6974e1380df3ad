#!/usr/bin/env bash
# Run every fuzz target (or those named in $TARGETS) for SECONDS each
# (default 30) with cargo-fuzz / libFuzzer, starting from the seeds below.
#
#   fuzz/run.sh 600                 # ten minutes each
#   TARGETS=fll_read fuzz/run.sh 60
#   KEEP=1 fuzz/run.sh 600          # ... and minimise each corpus into fuzz/kept/
#
# Every run starts from the seeds and from the minimised corpus kept in the
# repository (fuzz/kept/<target>/, made by KEEP=1 runs), so CI's short run
# begins where the long runs stopped; corpus/ is the (ignored) working copy.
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
targets="${TARGETS:-fll_read config_toml policy_json trace_csv}"
# Seeds: the shipped rule base and scenario, a small policy file, a short trace.
mkdir -p corpus/fll_read corpus/config_toml corpus/policy_json corpus/trace_csv
cp ../rules/paper.fll corpus/fll_read/paper.fll
cp ../configs/paper.toml corpus/config_toml/paper.toml
cp seeds/policy_json/small.json corpus/policy_json/small.json
cp seeds/trace_csv/short.csv corpus/trace_csv/short.csv
for t in $targets; do
    if [ -d "kept/$t" ]; then cp kept/"$t"/* "corpus/$t/" 2>/dev/null || true; fi
done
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
    if [ "${KEEP:-0}" = 1 ]; then
        # The smallest set of inputs with the same coverage, kept in the repository.
        cargo fuzz cmin -O -a -s none "$t" "corpus/$t" -- -max_len=16384 -timeout=10 \
            -rss_limit_mb=2048 >"logs/$t.cmin.log" 2>&1
        rm -rf "kept/$t" && mkdir -p "kept/$t" && cp corpus/"$t"/* "kept/$t/"
        echo "kept $(ls "kept/$t" | wc -l) inputs ($(du -sh "kept/$t" | cut -f1)) in fuzz/kept/$t"
    fi
done
