#!/bin/bash
# Issue 14's evaluation: TAMPC at medium on evaluation seeds 100000-100029, the next decision
# prepared during each action (on, the defaults) and every decision from scratch with
# all the samples (off: lookahead=false, q_halving=false, the planner as it was).
# "on" runs one episode at a time on both cores, so that its waits are those of this
# 2-core machine; "off" runs two at a time (its outcomes do not depend on time).
set -e
cd "$(dirname "$0")/../.."
. results/sweeplib.sh
TASKS=push-high,push-changing,push-L,clutter
D=results/lookahead
resume $D/on
$T sweep --scenarios $TASKS --planners tampc --levels medium --scenes 30 --first-seed 100000 \
  --workers 1 --out $D/on
keep $D/on
resume $D/off
$T sweep --scenarios $TASKS --planners tampc --levels medium --scenes 30 --first-seed 100000 \
  --workers 2 --set lookahead=false --set q_halving=false --out $D/off
keep $D/off
# tables: tamp report results/lookahead/on, tamp report results/lookahead/off
