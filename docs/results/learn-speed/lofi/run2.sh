#!/bin/bash
# dt = 1/30 training, seeds 2 and 3, then seeds 1-3 held out like the 10-seed study:
# 200 episodes from eval seed 11 at full fidelity (configs/paper.toml), fast engine.
set -u
B=/tmp/forage-learn
cd /work/main
for s in 2 3; do
  d=/work/runs15/lofi/dt30-s$s
  rm -rf $d
  /usr/bin/time -f "%e %U" -o $d.time $B train --seed $s --config /work/runs15/lofi/dt30.toml --out $d -q > $d.train.out 2>&1
done
for s in 1 2 3; do
  d=/work/runs15/lofi/dt30-s$s; [ $s = 1 ] && d=/work/runs15/lofi/dt30
  $B eval --policy $d/best.json --episodes 200 --seed 11 --engine fast --config configs/paper.toml --json > $d.heldout.json 2>/dev/null
  echo "dt30 seed $s $( [ -f $d.time ] && cat $d.time ) heldout200 $(python3 -c "import json;r=json.load(open('$d.heldout.json'));print(r['success_rate'])")" >> /work/runs15/lofi/summary2.txt
done
