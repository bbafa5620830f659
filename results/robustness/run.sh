#!/bin/bash
# Does TAMPC's advantage survive a world it does not know? TAMPC, UAMPC and MPC at medium
# (the planners assume b = 0.075) under the exact, mild and lab realities, evaluation
# seeds 100000-100019. Resumable; `tamp report results/robustness` prints the table.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=${OUT:-results/robustness}
resume $D
bench $D tampc/push-low/first,tampc/push-high/first,uampc/push-high/first,mpc/push-high/first
start_load_log $D
$T sweep --scenarios push-low,push-high --planners tampc,uampc,mpc --levels medium \
  --realities exact,mild,lab --scenes "${SCENES:-20}" --first-seed 100000 --workers "${WORKERS:-2}" --out $D
keep $D
