#!/bin/bash
# Issue 26's "cheaper repair": a re-evaluation that judges only the K prepared candidates of
# least value (lookahead_reevaluate_top=K; 0, the default, judges all five), TAMPC at medium,
# one episode at a time on both cores (the waits are this 2-core machine's), the settings
# of a task one after the other so that they share the hour. Resumable per directory.
#   tune: push-high tuning seeds 0-29, K = 0 (as today), 2, 3
#   eval: evaluation seeds 100000-100029, K = 0 and the K chosen on the tuning seeds
#         (EVAL_K; 3, chosen on them), on push-high and clutter, then push-changing and push-L
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/top
start_load_log $D
run() {  # run DIR TASK FIRST_SEED K
  cell "$D/$1" --scenarios "$2" --planners tampc --levels medium --scenes 30 \
    --first-seed "$3" --workers 1 --set lookahead_reevaluate_top="$4"
}
K=${EVAL_K:-3}
for phase in ${PHASES:-tune eval}; do
  if [ "$phase" = tune ]; then
    for k in 0 2 3; do run tune/top$k push-high 0 $k; done
  else
    for task in push-high clutter push-changing push-L; do
      for k in 0 $K; do run eval/$task-top$k $task 100000 $k; done
    done
  fi
done
# tables: tamp report results/lookahead/top/tune/top0 (and each other directory)
