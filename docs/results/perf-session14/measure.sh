#!/bin/bash
# Session 14's measurements of issue #16, in one job on a quiet machine.
set -u
B=${1:-/work/main/target/release/forage}
cd /work/main
R=/work/runs14/measure; mkdir -p $R
echo "start $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg) commit $(git rev-parse --short HEAD)" > $R/log
$B bench -q > $R/bench.txt 2>&1
$B bench --json -q --quick > $R/bench-quick.json 2>&1
echo "bench done $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)" >> $R/log
/tmp/forage-peers-venv/bin/python ../shared/peers/vmas_bench.py --agents 3 --num-envs 1 1024 32768 --threads 1 --actions random > $R/vmas.txt 2>&1
echo "vmas done $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)" >> $R/log
for i in 1 2 3; do
  for e in rapier fast; do
    /usr/bin/time -f "$e %U %S %e" -a -o $R/eval-time.txt $B eval --episodes 40 --seed 9 --threads 1 --engine $e --json > $R/eval-$e.json 2>/dev/null
  done
done
echo "eval done $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)" >> $R/log
rm -rf /work/runs14/train-s1
/usr/bin/time -f "train %U %S %e %MkB" -o $R/train-time.txt $B train --seed 1 --out /work/runs14/train-s1 -q > $R/train.txt 2>&1
echo "train done $(date -u +%H:%M:%S) load $(cut -d' ' -f1-3 /proc/loadavg)" >> $R/log
