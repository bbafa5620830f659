#!/usr/bin/env bash
# The crash matrix (every case, slow ones too) and the full disk, then table.md.
set -euo pipefail
cd "$(dirname "$0")/../.."
.venv/bin/pytest -q -m "" -o junit_family=xunit1 --junitxml=/tmp/crash.xml \
  tests/ros/test_crash_matrix.py "tests/ros/test_ur5_driver.py::test_bringup_ur5_driver_killed_mid_run"
.venv/bin/python results/crash/table.py /tmp/crash.xml > results/crash/table.md
