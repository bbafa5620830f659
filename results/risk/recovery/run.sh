#!/bin/bash
# Issue 25's recovery candidates (risk_recovery) on tuning seeds: TAMPC with the defaults
# and the centred prior (results/risk/final's setting) on push-high at high, tuning seeds
# 0-199, without (base/) and with 2 recovery candidates (recovery2/). The recovery
# candidates exist only where the target is in the margin, so an episode that never puts
# it there makes the same decisions in both. Resumable. `tamp report results/risk/recovery`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/recovery
S=${SCENES:-200}
start_load_log $D
run() {  # run NAME SETTINGS...
  local o=$D/$1; shift; mkdir -p $o; resume $o
  $T sweep --scenarios push-high --planners tampc --levels high --scenes "$S" --first-seed 0 \
    --set param_prior=results/risk/priors/centred.yaml "$@" --out $o
  keep $o
}
run base
run recovery2 --set risk_recovery=2
