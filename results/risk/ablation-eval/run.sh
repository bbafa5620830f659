#!/bin/bash
# Issue 25's ablation on evaluation seeds (push-high, TAMPC at medium, 200 scenes, the seeds
# of results/study and results/risk): the levers that no other directory runs alone.
#   constraint/  the chance constraint over the Q samples only (no confirmation samples,
#                no fallback)
#   prior/       the paper's rule with parameter uncertainty in the samples (the centred
#                prior of results/risk/priors), no constraint
#   all/         the defaults (constraint, confirmation samples, fallback) with that prior
# The paper's rule is results/study, the constraint with its confirmation samples
# results/risk/study, and with the fallback (the defaults) results/risk/fallback/study.
# Resumable; one episode at a time on both cores. `tamp report results/risk/ablation-eval`.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/ablation-eval
run() {  # run NAME SETTINGS...
  local o=$D/$1; shift; mkdir -p $o; resume $o
  start_load_log $o
  $T sweep --scenarios push-high --planners tampc --levels medium --scenes "${SCENES:-200}" \
    --first-seed 100000 "$@" --out $o
  keep $o
  kill $LOAD_LOG_PID 2>/dev/null || true
}
run constraint --set risk_confirm_samples=0 --set risk_fallback=false
run prior --set risk_unsafe_share=1.0 --set param_prior=results/risk/priors/centred.yaml
run all --set param_prior=results/risk/priors/centred.yaml
