#!/bin/bash
# Issue 25: where the chance constraint's remaining drops come from. TAMPC with the defaults
# on push-high at high (the level with the most drops), tuning seeds 0-199; its records carry
# each decision's judged unsafe share (unsafe_shares), so each drop reads as "no candidate
# qualified, the least risky was taken" or "a qualifying push dropped it". Resumable.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/tails/high
mkdir -p $D; resume $D
start_load_log $D
$T sweep --scenarios push-high --planners tampc --levels high --scenes 200 --first-seed 0 --out $D
keep $D
