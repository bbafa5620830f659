#!/bin/bash
# The calibration experiments of docs/calibration.md, resumable:
# each bringup run is skipped when its record is there. MCAP recordings stay in runs/ (not
# committed: 1-2 MB each); their records, the calibrations and plots are committed here.
#   1. recovering a known b: the exact reality with a true b of 0.05, 0.1, then 0.15, while
#      the planner assumes medium; 10 push-high runs each on evaluation seeds 100000-100009.
#   2. closing the loop on lab: 5 push-high runs on tuning seeds 0-4 to calibrate b (a
#      calibration is tuning), then TAMPC with that b, with b = 0 and with b = high on
#      lab, 20 evaluation seeds each (in-process sweep). Its committed files are older
#      than part 1's (lab.json's reading is the covariance about the samples' mean):
#      remove them to run it again.
set -euo pipefail
cd "$(dirname "$0")/../.."
PY=.venv/bin/python
OUT=results/calibration
runs() {  # runs NAME REALITY SEED...
  local name=$1 reality=$2; shift 2
  mkdir -p runs/calibration/$name
  for s in "$@"; do
    grep -q "\"seed\": $s," $OUT/$name.jsonl 2>/dev/null && continue
    $PY bringup_scripts/bringup.py --scenario push-high --seed $s --reality $reality \
      --record runs/calibration/$name/push-high-$s.mcap --json | tail -1 >> $OUT/$name.jsonl \
      || true  # a failed run is recorded too (its record says why)
  done
}
runs true_b005 $OUT/true_b005.yaml $(seq 100000 100009)
runs true_b010 $OUT/true_b010.yaml $(seq 100000 100009)
runs true_b015 $OUT/true_b015.yaml $(seq 100000 100009)
runs lab lab 0 1 2 3 4
for name in true_b005 true_b010 true_b015 lab; do
  [ -f $OUT/$name.json ] && continue  # already calibrated
  .venv/bin/tamp calibrate runs/calibration/$name/*.mcap --out $OUT/$name.json > $OUT/$name.txt
done
. results/sweeplib.sh
resume $OUT/closing_the_loop
.venv/bin/tamp sweep --scenarios push-high --planners tampc --realities lab --scenes 20 \
  --levels $OUT/lab.json,none,high --out $OUT/closing_the_loop
keep $OUT/closing_the_loop
