#!/bin/bash
# The calibration estimator's spread (docs/calibration.md): 20 sets of 4 tuning scenes at a
# true b of 0.05 and 0.1, then 20 calibration seeds on the test's committed recordings.
# Resumable: spread.py skips the lines already in spread.jsonl and mc.jsonl.
set -e
cd "$(dirname "$0")/../../.."
.venv/bin/python results/calibration/spread/spread.py --sets 20 --mc 20
