#!/bin/bash
# Issue 25: the chance constraint with a buffer (risk_buffer_m): a sample counts as unsafe
# already this far inside the safe zone, so that fewer tail outcomes reach the margin,
# where the fallback has no answer (docs/planner.md). TAMPC with the defaults and the
# centred prior on push-high at high, tuning seeds 0-199 (the baseline, buffer 0, is
# results/risk/recovery/base: the same settings and decisions):
#   tune/BUFFER/   BUFFER = 0.01, 0.02 m, side by side (`run.sh`)
#   eval/0.01/     evaluation seeds 100000-100199 at high, medium and low (`run.sh eval`),
#                  against results/risk/final/study (the same seeds, buffer 0)
# Resumable. `tamp report results/risk/buffer/tune/BUFFER`. tune/0.02 was stopped at 191
# episodes, once 0.01 had done better.
# Measured and not adopted (docs/planner.md, "A buffer inside the safe zone").
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/buffer
mkdir -p $D
start_load_log $D
if [ "${1:-tune}" = eval ]; then
  cell $D/eval/0.01 --scenarios push-high --planners tampc --levels high,medium,low \
    --scenes "${SCENES:-200}" --first-seed 100000 --set risk_buffer_m=0.01 --workers 2
  exit
fi
for buffer in ${BUFFERS:-0.01 0.02}; do
  cell $D/tune/$buffer --scenarios push-high --planners tampc --levels high \
    --scenes "${SCENES:-200}" --first-seed 0 --set param_prior=results/risk/priors/centred.yaml \
    --set risk_buffer_m=$buffer &
done
wait
