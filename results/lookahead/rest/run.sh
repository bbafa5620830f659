#!/bin/bash
# Issue 26: repair at rest (lookahead_at_rest): the repair begins once every object rests
# after the push, within t_rest, instead of at t_rest's end. TAMPC at medium, tuning
# seeds 0-19 (push-high) and 0-9 (push-changing, clutter), two episodes at a time; the time limit and the waits compared on the work clock
# (bench.json: results/study-final/defaults/bench.json's workloads, `tamp bench` on the
# idle machine, and tampc/clutter/first benched on the idle machine on 2026-12-23), which
# load does not change. SETTINGS: each NAME or NAME:PARAM=VALUE,...:
#   tune/off/   as before (at t_rest's end): lookahead_at_rest=false, lookahead_reevaluate_top=0
#   tune/on/    repaired at rest: lookahead_at_rest=true, lookahead_reevaluate_top=0
#   tune/on3/   and re-evaluating only the best three: lookahead_reevaluate_top=3 (the
#               defaults since)
# TASKS: TASK:SCENES entries. Resumable; `tamp report results/lookahead/rest/tune/NAME/TASK`.
# The waits on the work clock, and how soon after the push the objects rested:
# `.venv/bin/python results/lookahead/rest/waits.py DIR...`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/rest
start_load_log $D/tune
OFF=lookahead_at_rest=false,lookahead_reevaluate_top=0
for entry in ${SETTINGS:-off:$OFF on:lookahead_at_rest=true,lookahead_reevaluate_top=0 on3}; do
  setting "$entry"
  for task in ${TASKS:-push-high:20 push-changing:10 clutter:10}; do
    tampc_cell "$D/tune/$name/${task%:*}" "$task" 0 2 $D/bench.json "${sets[@]}"
  done
done
