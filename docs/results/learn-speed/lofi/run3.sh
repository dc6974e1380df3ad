#!/bin/bash
# dt = 1/30 training, seeds 4-10 (seeds 1-3: run.sh, run2.sh), each held out like the
# 10-seed study: 200 episodes from eval seed 11 at full fidelity (configs/paper.toml), fast engine.
set -u
B=/tmp/forage-learn
cd /work/main
for s in 4 5 6 7 8 9 10; do
  d=/work/runs15/lofi/dt30-s$s
  rm -rf $d
  /usr/bin/time -f "%e %U" -o $d.time $B train --seed $s --config /work/runs15/lofi/dt30.toml --out $d -q > $d.train.out 2>&1
  $B eval --policy $d/best.json --episodes 200 --seed 11 --engine fast --config configs/paper.toml --json > $d.heldout.json 2>/dev/null
  echo "dt30 seed $s $(cat $d.time) heldout200 $(python3 -c "import json;r=json.load(open('$d.heldout.json'));print(r['success_rate'])")" >> /work/runs15/lofi/summary2.txt
done
