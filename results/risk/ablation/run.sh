#!/bin/bash
# Issue 25's ablation, on tuning seeds 0-149 (push-high, TAMPC at medium): the paper's rule,
# the chance constraint over the Q samples alone, with its confirmation samples drawn at
# once (confirmed/, the code of 0d82b27 before it was committed) and in batches that stop
# early (batched/, the defaults). `tamp report results/risk/ablation/<name>`. paper/ ran
# at ccd358a, before the risk settings existed (the same rule as risk_unsafe_share=1).
# Resumable; confirmed/ cannot be re-run by today's code, which always batches.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/ablation
run() {  # run NAME SETTINGS...
  local o=$D/$1; shift; mkdir -p $o; resume $o
  $T sweep --scenarios push-high --planners tampc --levels medium --scenes 150 --first-seed 0 \
    "$@" --out $o
  keep $o
}
run paper --set risk_unsafe_share=1.0 --set risk_confirm_samples=0
run constraint --set risk_confirm_samples=0
run batched
