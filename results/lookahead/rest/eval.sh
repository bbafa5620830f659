#!/bin/bash
# Issue 26, what it must show: TAMPC at medium, evaluation seeds 100000-100029, 30 scenes
# per task, the final pipeline beside the planner as it was (`--set` turns the new parts
# off), on the same seeds and the same machine, at the same time (the two settings of a
# task one after the other, two episodes at a time). The time limit and the waits on the
# work clock (bench.json, as in run.sh), which load does not change; `waits.py --threads 2`
# gives them at the bench's rate for one episode on both cores.
#   eval/final/   the defaults (repair at rest, re-evaluating the best three)
#   eval/before/  lookahead_at_rest=false, lookahead_reevaluate_top=0: the planner before
# SETTINGS and TASKS as in run.sh. Resumable; `tamp report results/lookahead/rest/eval/NAME/TASK`.
# before/push-L was stopped after 16 of its 30 scenes (committed as a partial cell).
# Push-changing took more actions with the defaults (12.7 against 10.4 per episode; the
# repair at rest alone, rest-only/push-changing, 12.4): the episodes' sensitivity, not the
# setting's (perturb.sh: under 0.3 mm of motion-capture noise the order reverses). The
# rest-only cell was run by
#   SETTINGS="rest-only:lookahead_reevaluate_top=0" TASKS="push-changing:30" \
#     results/lookahead/rest/eval.sh
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/rest
E=$D/eval
mkdir -p $E
start_load_log $E
for task in ${TASKS:-push-high:30 clutter:30 push-changing:30 push-L:30}; do
  for entry in ${SETTINGS:-final before:lookahead_at_rest=false,lookahead_reevaluate_top=0}; do
    setting "$entry"
    tampc_cell "$E/$name/${task%:*}" "$task" 100000 2 $D/bench.json "${sets[@]}"
  done
done
