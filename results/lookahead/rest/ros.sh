#!/bin/bash
# Issue 26 over ROS, the repair at rest: `make demo`'s bringup (push-high seed 1, TAMPC,
# the sim bridge in real time), 5 runs per setting, alternating (ros.txt):
#   before   lookahead_at_rest=false, lookahead_reevaluate_top=0: the planner before
#   final    the defaults
#   process  the defaults and planner_process=true (the preparation from the action's start)
# then 20 push-high scenes (evaluation seeds 100000-100019), once each, with the setting
# named by BEST (default process) (ros20.txt). One line per run: outcome, actions, total
# and execution (s), their ratio, the largest /tamp/cmd_vel gap (results/lookahead/process/gaps.py).
set -e
cd "$(dirname "$0")/../../.."
D=results/lookahead/rest
BEFORE=before:lookahead_at_rest=false,lookahead_reevaluate_top=0
PROCESS=process:planner_process=true
[ -n "$SKIP_DEMO" ] || OUT_FILE=$D/ros.txt SETTINGS="$BEFORE final $PROCESS" \
  results/lookahead/process/run.sh
case ${BEST:-process} in process) best=$PROCESS;; *) best=${BEST};; esac
OUT_FILE=$D/ros20.txt RUNS=1 SEEDS="$(seq -s ' ' 100000 100019)" SETTINGS="$best" \
  results/lookahead/process/run.sh
