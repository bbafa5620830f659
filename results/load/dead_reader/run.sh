#!/bin/bash
# dead_reader.py in both publication modes, RUNS times each, alternating; out.txt.
set -e
cd "$(dirname "$0")/../../.."
O=results/load/dead_reader/out.txt
: > $O
for k in $(seq ${RUNS:-3}); do
  for mode in SYNCHRONOUS ASYNCHRONOUS; do
    RMW_FASTRTPS_PUBLICATION_MODE=$mode .venv/bin/python results/load/dead_reader/dead_reader.py | tail -1 | tee -a $O
  done
done
echo "load: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores" >> $O
