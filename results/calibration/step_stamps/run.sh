#!/bin/bash
# Part 1 of results/calibration/run.sh again (recovering a known b: the exact reality with a
# true b of 0.05, 0.1, 0.15; 10 push-high bringup runs each, evaluation seeds
# 100000-100009, the planner at medium), recorded after the sim bridge began stamping each
# state with its physics step's due time (docs/calibration.md). Resumable: a run is skipped
# when its record is here. MCAPs in runs/calibration/$SET/ (not committed).
#   SET: the results directory under results/calibration (default step_stamps);
#   LEVELS: the true b's, as in the reality files' names (default "005 010 015").
set -euo pipefail
cd "$(dirname "$0")/../../.."
PY=.venv/bin/python
SET=${SET:-step_stamps}
OUT=results/calibration/$SET
RUNS=runs/calibration/$SET
mkdir -p $OUT
for b in ${LEVELS:-005 010 015}; do
  name=true_b$b
  mkdir -p $RUNS/$name
  for s in $(seq 100000 100009); do
    grep -q "\"seed\": $s," $OUT/$name.jsonl 2>/dev/null && continue
    $PY bringup_scripts/bringup.py --scenario push-high --seed $s \
      --reality results/calibration/$name.yaml \
      --record $RUNS/$name/push-high-$s.mcap --json | tail -1 \
      >> $OUT/$name.jsonl || true  # a failed run is recorded too (its record says why)
  done
  [ -f $OUT/$name.json ] || .venv/bin/tamp calibrate $RUNS/$name/*.mcap \
    --out $OUT/$name.json > $OUT/$name.txt
done
echo "load: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores" > $OUT/load.txt
