#!/bin/bash
# One niceness per GIL (tamp_planner/ros/priority.py), as root:
#   1. inversion.py with its worker at 0 and at -10, RUNS (3) times each, alternating,
#      beside two busy loops at -10;
#   2. `make demo`'s bringup (push-high seed 1) beside one busy loop at -10, RUNS times per
#      code, alternating: "before" is BEFORE (a commit: the node's episode thread and the
#      driver at normal priority), run from a worktree through PYTHONPATH; "after" the
#      working tree. The largest command gap of each run from its MCAP (gaps.py);
#   3. the same without the busy loop, QUIET_RUNS (6) times per code, alternating.
# out.txt.
set -e
cd "$(dirname "$0")/../../.."
export AMENT_PREFIX_PATH=$PWD/.venv ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
D=results/load/gil_priority
O=$D/out.txt
tmp=$(mktemp -d)
hogs=()
cleanup() { kill "${hogs[@]}" 2>/dev/null || true; git worktree remove --force "$tmp/before" 2>/dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
hog() { nice -n -10 python3 -c "while True: pass" & hogs+=($!); }
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores, $(git rev-parse --short HEAD) and the working tree" > $O
hog; hog
for i in $(seq "${RUNS:-3}"); do
  for n in 0 -10; do .venv/bin/python $D/inversion.py $n 15 | tee -a $O; done
done
kill "${hogs[@]}"; hogs=()
git worktree add -q --detach "$tmp/before" "${BEFORE:-HEAD}"
B=$tmp/before
OLD="$B/tamp_planner:$B/tamp_sim_bridge:$B/tamp_ur5_driver:$B/tamp_bringup"
pairs() {  # pairs N DOMAIN: N bringup runs per code, alternating, on domains DOMAIN+i
  for i in $(seq "$1"); do
    for code in before after; do
      rm -f "$tmp/run.mcap"
      if [ $code = before ]; then pp=$OLD; else pp=; fi
      PYTHONPATH=$pp .venv/bin/python bringup_scripts/bringup.py --robot sim --scenario push-high \
        --seed 1 --planner tampc --record "$tmp/run.mcap" --domain $(($2 + i)) --json 2>/dev/null \
        | tail -1 > "$tmp/summary.json" || true
      echo "$code $i: $(.venv/bin/python results/lookahead/process/gaps.py "$tmp/summary.json" "$tmp/run.mcap")" | tee -a $O
    done
  done
}
hog
pairs "${RUNS:-3}" 80
kill "${hogs[@]}"; hogs=()
echo "without the busy loop:" >> $O
pairs "${QUIET_RUNS:-6}" 90
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min)" >> $O
