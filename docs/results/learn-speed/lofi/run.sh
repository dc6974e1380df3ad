#!/bin/bash
# Train on a lower-fidelity fast world, evaluate on the reference (rapier, dt = 1/60, 4 substeps).
set -u
B=/tmp/forage-learn
cd /work/main
while pgrep -f "learn-speed/run.sh" > /dev/null; do sleep 5; done
for v in dt30 sub1; do
  d=/work/runs15/lofi/$v
  rm -rf $d
  /usr/bin/time -f "%e %U" -o $d.time $B train --seed 1 --config /work/runs15/lofi/$v.toml --out $d -q > $d.train.out 2>&1
  $B eval --policy $d/best.json --episodes 1000 --seed 4 --engine rapier --config configs/paper.toml --json > $d.eval.json 2> $d.eval.err
  echo "$v $(cat $d.time) $(python3 -c "import json;r=json.load(open('$d.eval.json'));print(r['success_rate'], r['success_ci95'])")" >> /work/runs15/lofi/summary.txt
done
