#!/bin/bash
# A second draw of step_stamps/run.sh (LEVELS, default 015), on an idle machine. Part 1 of results/calibration/run.sh again (recovering a known b: the exact reality with a
# true b of 0.05, 0.1, 0.15; 10 push-high bringup runs each, evaluation seeds
# 100000-100009, the planner at medium), recorded after the sim bridge began stamping each
# state with its physics step's due time (docs/calibration.md). Resumable: a run is skipped
# when its record is here. MCAPs in runs/calibration/step_stamps_idle/ (not committed).
set -euo pipefail
cd "$(dirname "$0")/../../.."
PY=.venv/bin/python
OUT=results/calibration/step_stamps_idle
for b in ${LEVELS:-015}; do
  name=true_b$b
  mkdir -p runs/calibration/step_stamps_idle/$name
  for s in $(seq 100000 100009); do
    grep -q "\"seed\": $s," $OUT/$name.jsonl 2>/dev/null && continue
    $PY bringup_scripts/bringup.py --scenario push-high --seed $s \
      --reality results/calibration/$name.yaml \
      --record runs/calibration/step_stamps_idle/$name/push-high-$s.mcap --json | tail -1 \
      >> $OUT/$name.jsonl || true  # a failed run is recorded too (its record says why)
  done
  [ -f $OUT/$name.json ] || .venv/bin/tamp calibrate runs/calibration/step_stamps_idle/$name/*.mcap \
    --out $OUT/$name.json > $OUT/$name.txt
done
echo "load: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores" > $OUT/load.txt
