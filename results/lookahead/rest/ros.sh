#!/bin/bash
# Issue 26 over ROS: `make demo`'s bringup (push-high seed 1, TAMPC, the sim bridge in real
# time), RUNS (5) runs per setting, alternating, into ros-node.txt:
#   before   lookahead_at_rest=false, lookahead_reevaluate_top=0, planner_process=false:
#            the planner before the repair at rest, in the node's own process
#   thread   planner_process=false: today's defaults, planned in the node's own process
#   final    the node's defaults (the repair at rest of the best three, in a process of
#            its own: NODE_SETTINGS since 1b7db32)
# then 20 push-high scenes (evaluation seeds 100000-100019), once each, with the node's
# defaults (ros20.txt). One line per run: outcome, actions, total and execution (s), their
# ratio, the largest /tamp/cmd_vel gap (results/lookahead/process/gaps.py); each file ends
# with `tamp bench` of push-high's first decision beside it. SKIP_DEMO=1 runs the 20 only.
# ros.txt came from this script at 0a1a3fe, when the node planned in its own process by
# default: its "final" is "thread" here, its "process" is "final".
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/rest
if [ -z "$SKIP_DEMO" ]; then
  OUT_FILE=$D/ros-node.txt SETTINGS="before:lookahead_at_rest=false,lookahead_reevaluate_top=0,planner_process=false
    thread:planner_process=false final" results/lookahead/process/run.sh
  bench_beside $D/ros-node.txt
fi
OUT_FILE=$D/ros20.txt RUNS=1 SEEDS="$(seq -s ' ' 100000 100019)" SETTINGS="final" \
  results/lookahead/process/run.sh
bench_beside $D/ros20.txt
