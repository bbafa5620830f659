#!/bin/bash
# The paper's simulation study (Sec. 8.1, Fig. 7) at its scale: push-low and push-high x
# TAMPC, UAMPC, MPC x the four levels, evaluation seeds 100000 and up, SCENES per cell
# (default 200). Resumable: rerun it and it goes on where it stopped. Two episodes run at
# once, one planning thread each; `tamp report results/study` prints the tables.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=results/study
resume $D
bench $D tampc/push-low/first,tampc/push-high/first,uampc/push-high/first,mpc/push-high/first
start_load_log $D
$T sweep --scenarios push-low,push-high --planners tampc,uampc,mpc --levels none,low,medium,high \
  --scenes "${SCENES:-200}" --first-seed 100000 --workers 2 --out $D
keep $D
