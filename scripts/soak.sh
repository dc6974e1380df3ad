#!/usr/bin/env bash
# Soak a long forage command (issue #38): run it, sample its resident memory
# (VmRSS + its threads, from /proc) and its open file descriptors every
# INTERVAL seconds, stop it after SECONDS if it is still running, and write
# the samples as CSV plus a one-line verdict: does RSS grow after warm-up
# (the first WARMUP seconds)? Linux only (/proc).
#
#   scripts/soak.sh OUT.csv SECONDS INTERVAL WARMUP -- forage train --out runs/soak ...
#
# The figures of docs/RELIABILITY.md come from:
#   scripts/soak.sh docs/results/soak/train.csv 3600 60 300 -- \
#       target/release/forage train --max-sim-steps 400000000 --seed 1 --out /tmp/soak-train -q
#   scripts/soak.sh docs/results/soak/sweep.csv 3600 10 60 -- \
#       target/release/forage sweep --param robots --policy policies/paper.json \
#       --episodes 1112 --engine fast --out /tmp/soak-sweep -q
set -euo pipefail
if [ $# -lt 6 ] || [ "$5" != "--" ]; then
  echo "usage: $0 OUT.csv SECONDS INTERVAL WARMUP -- COMMAND..." >&2
  exit 2
fi
out=$1 seconds=$2 interval=$3 warmup=$4
shift 5
mkdir -p "$(dirname "$out")"
tmp="$out.tmp$$"
echo "elapsed_s,rss_kb,fds,threads" > "$tmp"
"$@" > "$out.stdout" 2> "$out.stderr" &
pid=$!
t0=$(date +%s)
while kill -0 "$pid" 2>/dev/null; do
  now=$(( $(date +%s) - t0 ))
  rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  thr=$(awk '/^Threads:/ {print $2}' "/proc/$pid/status" 2>/dev/null || true)
  fds=$(ls "/proc/$pid/fd" 2>/dev/null | wc -l || true)
  [ -n "$rss" ] && echo "$now,$rss,$fds,$thr" >> "$tmp"
  if [ "$now" -ge "$seconds" ]; then
    kill -INT "$pid" 2>/dev/null || true
    sleep 5
    kill -KILL "$pid" 2>/dev/null || true
    break
  fi
  sleep "$interval"
done
wait "$pid" 2>/dev/null || true
mv "$tmp" "$out"
# The verdict: RSS after warm-up, first sample against the largest.
awk -F, -v w="$warmup" 'NR > 1 && $1 >= w {
    if (first == "") first = $2; if ($2 > max) max = $2; last = $2
    if (fmin == "" || $3 < fmin) fmin = $3; if ($3 > fmax) fmax = $3; n++ }
  END {
    if (n == 0) { print "no samples after warm-up"; exit 1 }
    printf "%d samples after %d s: RSS %d kB at warm-up, %d kB at the end, %d kB at most (%+.1f %%); fds %d-%d\n",
      n, w, first, last, max, 100 * (max - first) / first, fmin, fmax }' "$out"
