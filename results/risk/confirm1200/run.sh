#!/bin/bash
# Issue 25, exploratory and stopped: three times the confirmation samples
# (risk_confirm_samples=1200 per m/s) on push-high at high, tuning seeds 0-199, TAMPC with
# the centred prior; stopped after 64 episodes (seeds 0-63) once its cost was clear. Compare
# with the same seeds of results/risk/recovery/base. Resumable (sweeplib's resume/keep).
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/confirm1200
resume $D
$T sweep --scenarios push-high --planners tampc --levels high --scenes "${SCENES:-200}" \
  --first-seed 0 --set param_prior=results/risk/priors/centred.yaml \
  --set risk_confirm_samples=1200 --out $D
keep $D
