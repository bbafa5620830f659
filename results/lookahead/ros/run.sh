#!/bin/bash
# Issue 26 over ROS: `make demo`'s bringup (push-high seed 1, TAMPC, sim bridge in real time)
# RUNS times each, alternating, as today and with lookahead_reevaluate_top=3 and
# lookahead_keep_m=0.01 (results/lookahead/top, keep); one summary line per run in out.txt.
set -e
cd "$(dirname "$0")/../../.."
export AMENT_PREFIX_PATH=$PWD/.venv ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
O=results/lookahead/ros/out.txt
: > "$O"
tmp=$(mktemp -d)
for i in $(seq "${RUNS:-3}"); do
  for setting in today top3-keep10mm; do
    extra=()
    [ "$setting" = today ] || extra=(--param lookahead_reevaluate_top=3 --param lookahead_keep_m=0.01)
    line=$(.venv/bin/python bringup_scripts/bringup.py --robot sim --scenario push-high --seed 1 \
      --planner tampc --record "$tmp/run.mcap" --domain $((50 + i)) "${extra[@]}" 2>/dev/null \
      | head -1) || true
    echo "$setting: $line" | tee -a "$O"
  done
done
rm -rf "$tmp"
echo "load: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores, $(git rev-parse --short HEAD)" >> "$O"
