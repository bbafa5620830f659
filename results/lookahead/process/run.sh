#!/bin/bash
# Issue 26 over ROS, the planner in a process of its own (planner_process=true) against
# today: `make demo`'s bringup (push-high seed 1, TAMPC, sim bridge in real time), RUNS
# times each (5 by default), alternating; one line per run in OUT (out.txt) with the total
# and the execution (s), their ratio, and the largest gap (ms) between two commands on
# /tamp/cmd_vel in the run's MCAP (by the planner's header stamps; `gaps.py`).
# SETTINGS: the settings compared, each NAME or NAME:PARAM=VALUE,PARAM=VALUE (default
# "today process:planner_process=true"). out.txt came from the default;
#   OUT=out-prepare.txt SETTINGS="process-keep10mm:planner_process=true,lookahead_keep_m=0.01
#     process-keep10mm-prepare4:planner_process=true,lookahead_keep_m=0.01,lookahead_prepare=4"
# gave out-prepare.txt. SEEDS: the push-high seeds (default 1, make demo's), each run RUNS
# times per setting; OUT_FILE: write there instead of $D/$OUT. results/lookahead/rest/ros.sh
# runs it for the repair at rest.
set -e
cd "$(dirname "$0")/../../.."
export AMENT_PREFIX_PATH=$PWD/.venv ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
. results/sweeplib.sh
D=results/lookahead/process
O=${OUT_FILE:-$D/${OUT:-out.txt}}
: > "$O"
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores, $(git rev-parse --short HEAD)" >> "$O"
tmp=$(mktemp -d)
for i in $(seq "${RUNS:-5}"); do
 for seed in ${SEEDS:-1}; do
  for entry in ${SETTINGS:-today process:planner_process=true}; do
    setting "$entry" --param
    rm -f "$tmp/run.mcap"
    .venv/bin/python bringup_scripts/bringup.py --robot sim --scenario push-high --seed "$seed" \
      --planner tampc --record "$tmp/run.mcap" --domain $((50 + i)) --json "${sets[@]}" \
      2>/dev/null | tail -1 > "$tmp/summary.json" || true
    echo "$name, seed $seed: $(.venv/bin/python $D/gaps.py "$tmp/summary.json" "$tmp/run.mcap")" | tee -a "$O"
  done
 done
done
rm -rf "$tmp"
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min)" >> "$O"
