#!/bin/bash
# Issue 26's "keep band": a prepared decision kept as it is when the observed resting state
# is within lookahead_keep_m of the predicted one (default 2 mm; the median prediction error
# at medium is 12-21 mm). TAMPC at medium with lookahead_reevaluate_top=3 (results/lookahead/top),
# one episode at a time on both cores. Resumable per directory.
#   tune: push-high tuning seeds 0-29, keep 5 and 10 mm (2 mm: results/lookahead/top/tune/top3)
#   eval: evaluation seeds 100000-100029, keep 10 mm, on push-high (beside a second run of
#         2 mm, the machine's drift since results/lookahead/top/eval), clutter, push-changing
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/keep
start_load_log $D
run() {  # run DIR TASK FIRST_SEED KEEP_M
  cell "$D/$1" --scenarios "$2" --planners tampc --levels medium --scenes 30 \
    --first-seed "$3" --workers 1 --set lookahead_reevaluate_top=3 \
    --set lookahead_keep_m="$4"
}
for phase in ${PHASES:-tune eval}; do
  if [ "$phase" = tune ]; then
    for m in 0.005 0.01; do run tune/keep$m push-high 0 $m; done
  else
    run eval/push-high-keep0.002 push-high 100000 0.002
    for task in push-high clutter push-changing; do run eval/$task-keep0.01 $task 100000 0.01; done
  fi
done
# figures: .venv/bin/python results/lookahead/top/waits.py results/lookahead/keep/tune/*
