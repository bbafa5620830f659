#!/bin/bash
# A demonstration of the adaptivity measure (docs/results.md, "A measure of adaptivity"):
# push-high x TAMPC and UAMPC at medium, evaluation seeds 100000-100019, one episode at a
# time. Resumable; `tamp report results/adaptivity/demo` prints its tables.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/adaptivity/demo
resume $D
start_load_log $D
$T sweep --scenarios push-high --planners tampc,uampc --levels medium \
  --scenes "${SCENES:-20}" --first-seed 100000 --workers 1 --out $D
keep $D
