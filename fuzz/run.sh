#!/usr/bin/env bash
# Run every fuzz target (or those named in $TARGETS) for SECONDS each
# (default 30) with cargo-fuzz / libFuzzer, starting from the seeds below.
#
#   fuzz/run.sh 600                 # ten minutes each
#   TARGETS=fll_read fuzz/run.sh 60
#   KEEP=1 fuzz/run.sh 600          # ... and minimise each corpus into fuzz/kept/
#
# Every run starts from the seeds and from the minimised corpus kept in the
# repository (fuzz/kept/<target>.tar.gz, made by KEEP=1 runs; one compressed
# archive a target, as a thousand small files would crowd the history), so
# CI's short run begins where the long runs stopped; corpus/ is the (ignored)
# working copy.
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
    if [ -f "kept/$t.tar.gz" ]; then tar -xzf "kept/$t.tar.gz" -C "corpus/$t"; fi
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
        # Reproducible bytes: sorted names, no times or owners in the archive.
        mkdir -p kept
        tar --sort=name --mtime=@0 --owner=0 --group=0 --numeric-owner \
            -C "corpus/$t" -cf - . | gzip -9n > "kept/$t.tar.gz.tmp"
        mv "kept/$t.tar.gz.tmp" "kept/$t.tar.gz"
        echo "kept $(ls "corpus/$t" | wc -l) inputs in fuzz/kept/$t.tar.gz ($(du -h "kept/$t.tar.gz" | cut -f1))"
    fi
done
