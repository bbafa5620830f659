#!/bin/bash
# Issue 25's evaluation: TAMPC with the chance constraint and its confirmation samples (the
# defaults since this directory's commit) on evaluation seeds, against the committed
# results/study (the paper's rule, same seeds; the current code reproduces its records).
#   study/  TAMPC on push-high (low, medium, high) and push-low (every level), 200 scenes
#   cells/  TAMPC and the paper's UAMPC (risk_unsafe_share=1) at medium under `lab` (100
#           scenes) and `worn` (worn.yaml, 50 scenes), one directory per planner
# Resumable; one episode at a time on both cores. `tamp report results/risk/<dir>`.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
D=${OUT:-results/risk}
S=${SCENES:-200}
mkdir -p $D/study; resume $D/study
bench $D/study tampc/push-low/first,tampc/push-high/first
start_load_log $D/study
$T sweep --scenarios push-high --planners tampc --levels low,medium,high --scenes "$S" \
  --first-seed 100000 --out $D/study
$T sweep --scenarios push-low --planners tampc --levels none,low,medium,high --scenes "$S" \
  --first-seed 100000 --out $D/study
keep $D/study
for p in tampc uampc; do
  o=$D/cells/$p; mkdir -p $o; resume $o
  set_paper=(); [ $p = uampc ] && set_paper=(--set risk_unsafe_share=1.0)
  $T sweep --scenarios push-high --planners $p --levels medium --realities lab \
    --scenes "${LAB_SCENES:-100}" --first-seed 100000 "${set_paper[@]}" --out $o
  $T sweep --scenarios push-high --planners $p --levels medium --realities $D/worn.yaml \
    --scenes "${WORN_SCENES:-50}" --first-seed 100000 "${set_paper[@]}" --out $o
  keep $o
done
