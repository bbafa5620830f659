#!/bin/bash
# Issue 25's candidate defaults on evaluation seeds: the defaults (chance constraint,
# confirmation samples, fallback) with parameter uncertainty in the samples (the centred
# prior, results/risk/priors/centred.yaml), TAMPC, the seeds of results/study:
#   study/  push-high at low, medium and high, push-low at every level, 200 scenes each.
#           Its medium push-high records are those of results/risk/ablation-eval/all
#           (the same settings and decisions; copied, not re-run).
#   cells/  push-high at medium under `lab` (100 scenes) and the worn cell
#           (results/risk/worn.yaml, 50 scenes); UAMPC there is results/risk/cells/uampc.
# Resumable; one episode at a time on both cores. `tamp report results/risk/final/<dir>`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/final
S=${SCENES:-200}
PRIOR=(--set param_prior=results/risk/priors/centred.yaml)
mkdir -p $D/study $D/cells; resume $D/study; resume $D/cells
[ -f $D/study/results.jsonl ] || gunzip -c results/risk/ablation-eval/all/results.jsonl.gz > $D/study/results.jsonl
bench $D/study tampc/push-low/first,tampc/push-high/first
start_load_log $D
$T sweep --scenarios push-high --planners tampc --levels low,high --scenes "$S" \
  --first-seed 100000 "${PRIOR[@]}" --out $D/study
keep $D/study
$T sweep --scenarios push-high --planners tampc --levels medium --realities lab \
  --scenes "${LAB_SCENES:-100}" --first-seed 100000 "${PRIOR[@]}" --out $D/cells
$T sweep --scenarios push-high --planners tampc --levels medium --realities results/risk/worn.yaml \
  --scenes "${WORN_SCENES:-50}" --first-seed 100000 "${PRIOR[@]}" --out $D/cells
keep $D/cells
$T sweep --scenarios push-low --planners tampc --levels none,low,medium,high --scenes "$S" \
  --first-seed 100000 "${PRIOR[@]}" --out $D/study
keep $D/study
