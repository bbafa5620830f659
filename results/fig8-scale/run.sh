#!/bin/bash
# Issue 28, section 3: Fig. 8 and clutter at scale. push-changing, clutter and push-L x
# TAMPC, UAMPC and MPC at medium, evaluation seeds 100000 and up, SCENES per cell (100 by
# default; push-L PUSH_L_SCENES, 60 by default, as committed: an episode takes about 1.3
# min on each of the two workers, so 60 per planner took 2 h, and 100 would take about 1.3
# h more: remove push-L/commit.txt and rerun with PUSH_L_SCENES=100). results/fig8
# holds the first 30 seeds of each cell on older code; these are the final planner's.
# One directory per task, cheapest first, so that a partial sweep leaves whole tasks
# behind. The time limit reads the work clock at the rates of bench.json (`tamp bench` on
# the idle machine, before the sweep; push-changing takes push-high's rates, clutter
# TAMPC's own; push-L each planner's own, benched before its sweep, since under the
# sweep's load MPC on the L ran at 1.3x its push-high rate, TAMPC and UAMPC at 0.6-0.7x
# theirs). Resumable: rerun it and it goes on where it stopped; results.jsonl.gz without
# commit.txt is a partial cell. Each task runs in passes of 20 seeds, all three planners
# in each, so that a partial cell stays balanced.
# `tamp report results/fig8-scale/TASK` prints a task's table with its adaptivity.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=results/fig8-scale
mkdir -p $D
bench $D tampc/push-high/first,uampc/push-high/first,mpc/push-high/first,tampc/clutter/first
start_load_log $D
task() {  # task NAME SCENES [WORKLOADS]: in passes of 20 seeds, each pass all three planners
  mkdir -p "$D/$1"
  if [ -n "${3:-}" ]; then bench "$D/$1" "$3"; fi  # its own rates, benched before its sweep
  [ -f "$D/$1/bench.json" ] || cp $D/bench.json "$D/$1/bench.json"
  cell_in_passes "$D/$1" 20 "$2" --scenarios "$1" --planners tampc,uampc,mpc --levels medium \
    --first-seed 100000 --workers 2
}
task push-changing "${SCENES:-100}"
task clutter "${SCENES:-100}"
task push-L "${PUSH_L_SCENES:-60}" tampc/push-L/first,uampc/push-L/first,mpc/push-L/first
