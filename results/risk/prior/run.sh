#!/bin/bash
# Issue 25's parameter-uncertainty lever on evaluation seeds: TAMPC at medium whose Q samples
# go round 4 model variants drawn from a prior (--set param_prior=FILE), in the two cells
# of results/risk/cells (same seeds; the committed tampc/ and uampc/ there are the planner
# without a prior and the paper's UAMPC):
#   worn-informed/  the worn cell (results/risk/worn.yaml), prior results/risk/priors/worn.yaml
#                   (what a lab that knows its surfaces are worn would state), 50 scenes
#   worn-centred/   the worn cell, prior results/risk/priors/centred.yaml (errors of a third
#                   either way: the size of the errors, not their sign), 50 scenes
#   lab-centred/    the `lab` reality, the centred prior (lab's own model ranges), 100 scenes
# Tuned on nothing: the priors were written from the cells' descriptions; a first look on
# tuning seeds 0-29 is in docs/planner.md. Resumable; one episode at a time on both cores.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=${OUT:-results/risk/prior}
run() {  # run DIR REALITY PRIOR SCENES
  local o=$D/$1; mkdir -p "$o"; resume "$o"
  $T sweep --scenarios push-high --planners tampc --levels medium --realities "$2" \
    --scenes "$4" --first-seed 100000 --set param_prior="$3" --out "$o"
  keep "$o"
}
start_load_log $D
run worn-informed results/risk/worn.yaml results/risk/priors/worn.yaml "${WORN_SCENES:-50}"
run worn-centred results/risk/worn.yaml results/risk/priors/centred.yaml "${WORN_SCENES:-50}"
run lab-centred lab results/risk/priors/centred.yaml "${LAB_SCENES:-100}"
