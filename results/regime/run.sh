#!/bin/bash
# Issue 28, section 1: where an uncertainty-blind planner fails. MPC, UAMPC and TAMPC on
# push-high, evaluation seeds 100000-100099 (SCENES per cell, 100 by default):
#   tau/0.05-beyond/   b beyond high, 0.15 and 0.2, at the model's tau = 0.05 s (b <= 0.1
#                      is the final study's, results/study-final/defaults);
#   tau/0.05-further/  b = 0.3 (where all three fall together: no cell beyond it);
#   mpc/VARIANT/       MPC with one of the fair MPC's three additions removed, b = 0.05-0.2:
#                      no-ceiling (mpc_max_speed=0: the 0.1 m/s ceiling), no-fresh
#                      (mpc_fresh=false: the fresh sequence beside the warm start), no-settle
#                      (settle_before_terminal=false: the terminal cost before t_rest).
# The noise scale tau (physics.noise_period) needs no cells of its own: a step's noise has
# variance b*||u||*h/tau (rollout.py), so only b/tau enters, and tau halved at b is tau at
# 2b, the same episode action for action (tests/core/test_rollout.py); tau x0.5 at the
# study's levels is b = 0.1-0.2 here, tau x2 is b = 0.025-0.05.
# Resumable: rerun it and it goes on where it stopped; a cell's results.jsonl.gz without
# commit.txt is a partial one. The time limit reads the work clock at the rates of
# bench.json (`tamp bench` on the idle machine, before the sweep).
# `.venv/bin/python results/regime/plot.py` prints the map as a table and draws regime.png.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=results/regime
S=${SCENES:-100}
mkdir -p $D
bench $D tampc/push-high/first,uampc/push-high/first,mpc/push-high/first
start_load_log $D
sweep() {  # sweep DIR PLANNERS LEVELS SETTING=VALUE...
  local out=$1 planners=$2 levels=$3; shift 3
  local sets=(); for s in "$@"; do sets+=(--set "$s"); done
  mkdir -p "$out"
  [ -f "$out/bench.json" ] || cp $D/bench.json "$out/bench.json"
  cell "$out" --scenarios push-high --planners "$planners" --levels "$levels" \
    --scenes "$S" --first-seed 100000 --workers 2 "${sets[@]}"
}
BEYOND=0.15,0.2
ALL=low,medium,high,0.15,0.2
sweep $D/tau/0.05-beyond tampc,uampc,mpc $BEYOND
sweep $D/mpc/no-ceiling mpc $ALL mpc_max_speed=0
sweep $D/mpc/no-fresh mpc $ALL mpc_fresh=false
sweep $D/mpc/no-settle mpc $ALL settle_before_terminal=false
sweep $D/tau/0.05-further tampc,uampc,mpc 0.3
