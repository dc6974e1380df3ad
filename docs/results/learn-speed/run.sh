#!/bin/bash
# Session 15: how good a policy the default trainer gives after a short budget.
# For each budget (macro steps) and seed: `forage train` with the defaults but
# --max-sim-steps, timed, then `forage eval` of its best.json on 200 episodes of
# the paper's setting on the reference (rapier) engine.
set -u
B=${1:-/work/main/target/release/forage}
OUT=${2:-/work/runs15/learn}
mkdir -p "$OUT"
cd /work/main
for budget in 1000000 2000000 4000000; do
  for seed in 1 2 3; do
    d=$OUT/b$budget-s$seed
    rm -rf "$d"
    /usr/bin/time -f "%e %U" -o "$d.time" "$B" train --seed "$seed" --max-sim-steps "$budget" --out "$d" -q > /dev/null 2>&1
    "$B" eval --policy "$d/best.json" --episodes 200 --seed 11 --engine rapier --json > "$d.eval.json" 2>/dev/null
    echo "$budget $seed $(cat "$d.time") $(python3 -c "import json;r=json.load(open('$d.eval.json'));print(r.get('success_rate', r))" 2>/dev/null)" >> "$OUT/summary.txt"
  done
done
