#!/bin/bash
# Issue 28, section 4: the paper's simulation study (Sec. 8.1, Fig. 7) on the final planner,
# 200 evaluation scenes per cell (seeds 100000 and up), push-high and push-low x the four
# levels:
#   defaults/  TAMPC, UAMPC and MPC with the defaults (the chance constraint and its
#              confirmation samples, the fallback, the centred prior; the repair at rest
#              of the best three prepared candidates, begun again from none at 0a1a3fe);
#   paper/     TAMPC under the paper's rule: no chance constraint, no confirmation
#              samples, no prior (the fallback is never reached without the constraint).
# Resumable: rerun it and it goes on where it stopped (a cell's results.jsonl.gz without
# its commit.txt is a partial one, committed as it came). Two episodes at once, one
# planning thread each. `tamp report results/study-final/defaults` prints the tables.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=results/study-final
S=${SCENES:-200}
PAPER=(--set risk_unsafe_share=1.0 --set risk_confirm_samples=0 --set param_prior=none)
mkdir -p $D/defaults $D/paper
bench $D/defaults tampc/push-low/first,tampc/push-high/first,uampc/push-high/first,mpc/push-high/first
[ -f $D/paper/bench.json ] || cp $D/defaults/bench.json $D/paper/bench.json
GRID=(--levels none,low,medium,high --scenes "$S" --first-seed 100000 --workers 2)
start_load_log $D/defaults  # each cell's own load.txt, which its report reads
cell $D/defaults --scenarios push-high,push-low --planners tampc,uampc,mpc "${GRID[@]}"
kill $LOAD_LOG_PID 2>/dev/null || true
start_load_log $D/paper
cell $D/paper --scenarios push-high,push-low --planners tampc "${GRID[@]}" "${PAPER[@]}"
