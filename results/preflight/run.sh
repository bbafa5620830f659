#!/usr/bin/env bash
# What `bringup --check` prints against the protocol fakes: a healthy cell, each thing a fake
# withholds (tests/ros/preflight_cases.py CASES) and the sim check; pasted in docs/robot.md
# ("Preflight: --check"). The fakes listen on 127.0.0.1 here (TAMP_FAKES_HOST), so that the
# outputs do not change with the process id; about 50 s.
set -euo pipefail
cd "$(dirname "$0")/../.."
export AMENT_PREFIX_PATH="$PWD/.venv" ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export TAMP_FAKES_HOST="${TAMP_FAKES_HOST:-127.0.0.1}"
.venv/bin/python tests/ros/preflight_cases.py > results/preflight/outputs.md
