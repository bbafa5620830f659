#!/bin/bash
# The fair MPC (horizon derived from the path, mpc_horizon 0) at b = 0 on push-high:
# a deterministic planner in a deterministic world, evaluation seeds 100000-100019.
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
resume results/mpc_fair
$T sweep --scenarios push-high --planners mpc --levels none --scenes 20 \
  --first-seed 100000 --workers 2 --out results/mpc_fair
keep results/mpc_fair
