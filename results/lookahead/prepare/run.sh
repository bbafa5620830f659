#!/bin/bash
# Issue 26's first lever, a first look: prepare for the distribution (lookahead_prepare=K:
# decisions from the prediction and K - 1 representative outcomes of the chosen action's
# samples; the nearest repaired). TAMPC at medium, tuning seeds 0-19 on push-high and
# 0-9 on push-changing, one episode at a time, the time limit and the waits compared on
# the work clock (bench.json: a copy of results/study-final/defaults/bench.json, `tamp
# bench` on the idle machine), which load does not change. SETTINGS: the settings, each
# NAME or NAME:PARAM=VALUE,PARAM=VALUE; the default:
#   1/              as before (K = 1)
#   4/              K = 4
#   1-keep10mm/     K = 1 with a 1 cm keep band (lookahead_keep_m=0.01)
#   4-keep10mm/     K = 4 with it
# TASKS: TASK:SCENES entries (default "push-high:20 push-changing:10"). Resumable; `tamp
# report results/lookahead/prepare/NAME/TASK`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/prepare
start_load_log $D
DEFAULT="1 4:lookahead_prepare=4 1-keep10mm:lookahead_keep_m=0.01
4-keep10mm:lookahead_prepare=4,lookahead_keep_m=0.01"
for entry in ${SETTINGS:-$DEFAULT}; do
  setting "$entry"
  for task in ${TASKS:-push-high:20 push-changing:10}; do
    tampc_cell "$D/$name/${task%:*}" "$task" 0 1 results/study-final/defaults/bench.json \
      "${sets[@]}"
  done
done
