#!/bin/bash
# Issue 26's first lever, a first look: prepare for the distribution (lookahead_prepare=K:
# decisions from the prediction and K - 1 representative outcomes of the chosen action's
# samples; the nearest repaired). TAMPC at medium, tuning seeds 0-19 on push-high and
# 0-9 on push-changing, K = 1 (as before) and K = 4 on the same seeds, one episode at a
# time, the time limit and the waits compared on the work clock (bench.json: a copy of
# results/study-final/defaults/bench.json, `tamp bench` on the idle machine), which load
# does not change. Resumable; `tamp report results/lookahead/prepare/K/TASK`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/prepare
start_load_log $D
for k in ${KS:-1 4}; do
  for task in push-high:20 push-changing:10; do
    out=$D/$k/${task%:*}
    mkdir -p $out
    [ -f $out/bench.json ] || cp results/study-final/defaults/bench.json $out/bench.json
    cell $out --scenarios "${task%:*}" --planners tampc --levels medium --scenes "${task#*:}" \
      --first-seed 0 --set lookahead_prepare=$k --workers 1
  done
done
