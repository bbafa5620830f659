#!/bin/bash
# Issue 26 over ROS, the first decision begun from the scene while the episode starts
# (lookahead_first_from_scene, on since c49fe79), against the first decision from scratch:
#   scratch  lookahead_first_from_scene=false
#   final    the node's defaults
# `make demo`'s bringup (push-high seed 1), 5 runs per setting, alternating (ros-first.txt),
# then the 20 push-high scenes of ros20.txt (evaluation seeds 100000-100019), each once per
# setting, alternating (ros20-first.txt). Lines as in ros.sh; each file ends with `tamp
# bench` beside it.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/rest
S="scratch:lookahead_first_from_scene=false final"
OUT_FILE=$D/ros-first.txt SETTINGS="$S" results/lookahead/process/run.sh
bench_beside $D/ros-first.txt
OUT_FILE=$D/ros20-first.txt RUNS=1 SEEDS="$(seq -s ' ' 100000 100019)" SETTINGS="$S" \
  results/lookahead/process/run.sh
bench_beside $D/ros20-first.txt
