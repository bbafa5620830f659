#!/bin/bash
# Issue 28, section 1: where an uncertainty-blind planner fails. MPC, UAMPC and TAMPC on
# push-high, evaluation seeds 100000-100099 (SCENES per cell, 100 by default), across
#   tau/T/          the noise scale tau = T s (physics.noise_period; 0.05 is the model's,
#                   0.025 doubles the noise's variance per step, 0.1 halves it), at b = 0.05,
#                   0.075, 0.1 and beyond high, 0.15 and 0.2;
#   mpc/VARIANT/    MPC with one of the fair MPC's three additions removed, tau 0.05:
#                   no-ceiling (mpc_max_speed=0: the 0.1 m/s ceiling), no-fresh
#                   (mpc_fresh=false: the fresh sequence beside the warm start), no-settle
#                   (settle_before_terminal=false: the terminal cost before t_rest).
# The cells run in the order most likely to show a failure first (b beyond high, the
# ceiling removed). Resumable: rerun it and it goes on where it stopped; a cell's
# results.jsonl.gz without commit.txt is a partial one. The time limit reads the work
# clock at the rates of bench.json (`tamp bench` on the idle machine, before the sweep).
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
sweep $D/tau/0.025 tampc,uampc,mpc $ALL physics.noise_period=0.025
sweep $D/tau/0.1 tampc,uampc,mpc $ALL physics.noise_period=0.1
