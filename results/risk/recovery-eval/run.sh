#!/bin/bash
# Issue 25's recovery candidates on evaluation seeds, after their tuning
# (results/risk/recovery): the defaults, the centred prior and risk_recovery=2, TAMPC on
# push-high at high, seeds 100000-100199; against results/risk/final/study's high rows (the
# same without recovery; an episode that never puts the object in the margin makes the
# same decisions in both). Resumable. `tamp report results/risk/recovery-eval`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/recovery-eval
mkdir -p $D; resume $D
start_load_log $D
$T sweep --scenarios push-high --planners tampc --levels ${LEVELS:-high} --scenes "${SCENES:-200}" \
  --first-seed 100000 --set param_prior=results/risk/priors/centred.yaml --set risk_recovery=2 \
  --out $D
keep $D
