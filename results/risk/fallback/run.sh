#!/bin/bash
# Issue 25's evaluation of the fallback (risk_fallback, on by default since this
# directory's commit) on evaluation seeds: TAMPC on push-high (low, medium, high), then
# push-low (every level), 200 scenes each; against results/risk/study (the chance
# constraint without the fallback, same seeds) and results/study (the paper's rule and
# UAMPC). Resumable; one episode at a time on both cores. `tamp report results/risk/fallback/study`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/fallback/study
S=${SCENES:-200}
mkdir -p $D; resume $D
bench $D tampc/push-low/first,tampc/push-high/first
start_load_log $D
$T sweep --scenarios push-high --planners tampc --levels low,medium,high --scenes "$S" \
  --first-seed 100000 --out $D
keep $D
$T sweep --scenarios push-low --planners tampc --levels none,low,medium,high --scenes "$S" \
  --first-seed 100000 --out $D
keep $D
