#!/bin/bash
# Issue 25: confirmation samples only near an edge (risk_confirm_near_m), with the centred
# prior, TAMPC on push-low, where the confirmation samples were most of the planning work.
#   tune/NEAR/   tuning seeds 0-199 at high, NEAR = 0 (every candidate confirmed), 0.05, 0.1
#   eval/0.1/    evaluation seeds 100000-100199 at every level, the chosen band; and
#   eval/0/      beside it, the same seeds at medium and high, every candidate confirmed
# On push-high nothing changes for NEAR >= 0.075: every point of the strip's safe zone is
# within 0.075 m of its side. Resumable. `tamp report results/risk/confirm-near/<dir>/NEAR`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/confirm-near
PRIOR=(--set param_prior=results/risk/priors/centred.yaml)
STAGE=${1:-tune}  # tune or eval
mkdir -p $D
start_load_log $D
if [ "$STAGE" = tune ]; then
  for near in ${NEARS:-0 0.05 0.1}; do
    cell $D/tune/$near --scenarios push-low --planners tampc --levels high \
      --scenes "${SCENES:-200}" --first-seed 0 "${PRIOR[@]}" --set risk_confirm_near_m=$near &
  done
  wait
else
  # the chosen band at every level, and beside it, in the same hour, every candidate
  # confirmed at the two levels whose time target was missed (at none and low its
  # decisions are those of results/risk/final/study)
  cell $D/eval/0.1 --scenarios push-low --planners tampc --levels none,low,medium,high \
    --scenes "${SCENES:-200}" --first-seed 100000 "${PRIOR[@]}" --set risk_confirm_near_m=0.1 &
  cell $D/eval/0 --scenarios push-low --planners tampc --levels medium,high \
    --scenes "${SCENES:-200}" --first-seed 100000 "${PRIOR[@]}" --set risk_confirm_near_m=0 &
  wait
fi
