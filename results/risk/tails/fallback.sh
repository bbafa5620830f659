#!/bin/bash
# Issue 25's fallback (risk_fallback, TAMPC.fallback) on the seeds of run.sh where it can
# change anything: those with a decision whose chosen share was above 0, i.e. where no
# candidate met the chance constraint. Every other episode draws the same random numbers
# and makes the same decisions as in high/ (checked on a few: fallback-check/). Records in
# fallback/, one `tamp sweep --scenes 1` per seed. Resumable.
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/risk/tails
mkdir -p $D/fallback $D/fallback-check; resume $D/fallback; resume $D/fallback-check
start_load_log $D/fallback
seeds=$(gunzip -c $D/high/results.jsonl.gz | .venv/bin/python -c "
import json, sys
print(' '.join(str(r['scene_seed']) for r in map(json.loads, sys.stdin)
               if any(s and s > 0 for s in r['unsafe_shares'])))")
for s in $seeds; do
  grep -q "\"scene_seed\": $s," $D/fallback/results.jsonl 2>/dev/null && continue
  $T sweep --scenarios push-high --planners tampc --levels high --scenes 1 --first-seed $s \
    --out $D/fallback
done
keep $D/fallback
for s in ${CHECK_SEEDS:-0 1 2}; do  # unaffected seeds: the same records as in high/
  grep -q "\"scene_seed\": $s," $D/fallback-check/results.jsonl 2>/dev/null && continue
  $T sweep --scenarios push-high --planners tampc --levels high --scenes 1 --first-seed $s \
    --out $D/fallback-check
done
keep $D/fallback-check
