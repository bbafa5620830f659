#!/bin/bash
# Fig. 8 and clutter: push-changing, push-L and clutter x TAMPC, UAMPC, MPC at medium,
# evaluation seeds 100000-100029. Resumable; `tamp report results/fig8` prints the table.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=results/fig8
resume $D
bench $D tampc/push-high/first,uampc/push-high/first,mpc/push-high/first,tampc/clutter/first
start_load_log $D
$T sweep --scenarios push-changing,push-L,clutter --planners tampc,uampc,mpc --levels medium \
  --scenes "${SCENES:-30}" --first-seed 100000 --workers 2 --out $D
keep $D
