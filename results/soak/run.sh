#!/usr/bin/env bash
# The soak: 30 consecutive push-low episodes in one bringup, on evaluation seeds
# 100000-100029, then the report (summary.md, processes.png). MCAPs go to runs/soak/.
set -euo pipefail
cd "$(dirname "$0")/../.."
.venv/bin/python bringup_scripts/bringup.py --scenario push-low --seed 100000 --episodes 30 \
  --json --record runs/soak/soak.mcap > results/soak/batch.log 2>&1 || true
sed -i "s#$(pwd)/##g" results/soak/batch.log   # no machine paths in the committed log
.venv/bin/python bringup_scripts/soak_report.py results/soak/batch.log --out results/soak
