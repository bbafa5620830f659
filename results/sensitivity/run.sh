#!/bin/bash
# Sensitivity: TAMPC at medium on push-low and push-high, evaluation seeds 100000-100029,
# one setting varied at a time from the defaults (the baseline is results/study's TAMPC
# medium cells, the same seeds). One directory per setting; resumable.
# `tamp report results/sensitivity` prints the table (rows in the order of order.txt) and
# draws sensitivity.png.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=results/sensitivity
start_load_log $D
run() {  # run NAME SETTING=VALUE...
  local out=$D/$1; shift
  resume "$out"
  local sets=(); for s in "$@"; do sets+=(--set "$s"); done
  $T sweep --scenarios push-low,push-high --planners tampc --levels medium \
    --scenes "${SCENES:-30}" --first-seed 100000 --workers 2 "${sets[@]}" --out "$out"
  keep "$out"
}
run default
run tau_x0.5 physics.noise_period=0.025
run tau_x2 physics.noise_period=0.1
run Q_5 q_samples=5
run Q_10 q_samples=10
run Q_40 q_samples=40
run w_e_x0.1 weights.w_edge=10
run w_e_x10 weights.w_edge=1000
run t_rest_0.2 t_rest=0.2
run t_rest_0.8 t_rest=0.8
run n_max_6 n_max=6
run n_max_14 n_max=14
$T report $D --plot
