#!/bin/bash
# RUNS bringup runs of push-high seed 5 (MPC) at --real-time-factor 3, each beside two busy
# loops, in publication mode MODE (default ASYNCHRONOUS, the stack's); one line per run in
# out-$MODE.txt: exit status and the recording check's findings (exit 4: a hole).
set -e
cd "$(dirname "$0")/../../.."
export AMENT_PREFIX_PATH=$PWD/.venv ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
MODE=${MODE:-ASYNCHRONOUS}
export RMW_FASTRTPS_PUBLICATION_MODE=$MODE
D=results/load/rtf3_commands
O=$D/out-$MODE.txt
: > "$O"
tmp=$(mktemp -d)
for i in $(seq "${RUNS:-6}"); do
  hogs=()
  for _ in 1 2; do timeout 120 python3 -c "while True: pass" & hogs+=($!); done
  rc=0
  out=$(.venv/bin/python bringup_scripts/bringup.py --robot sim --scenario push-high --seed 5 \
        --planner mpc --real-time-factor 3 --record "$tmp/run$i.mcap" --domain $((40 + i)) \
        --json 2>&1) || rc=$?
  kill "${hogs[@]}" 2>/dev/null || true
  wait "${hogs[@]}" 2>/dev/null || true
  echo "run $i exit $rc $(echo "$out" | grep -o '"recording": \[[^]]*\]')" | tee -a "$O"
done
rm -rf "$tmp"
echo "load: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores, $(git rev-parse --short HEAD) + working tree" >> "$O"
