#!/bin/bash
# Issue 25, evaluation seeds: risk_fallback_samples=200 with risk_recovery=2 (chosen by
# run.sh on tuning seeds) re-run on the push-high episodes of results/risk/final/study
# (the defaults with the centred prior) that entered the fallback, per level: the only
# episodes these settings can change (the rest decide identically; checked on the tuning
# seeds: no other episode of results/risk/recovery/recovery2 differs from base).
# One JSON line per episode, two at a time; resumable per level.
set -e
cd "$(dirname "$0")/../../.."
D=results/risk/fallback-samples/eval
mkdir -p $D
SETTINGS="--set param_prior=results/risk/priors/centred.yaml --set risk_fallback_samples=200 --set risk_recovery=2"
for level in low medium high; do
  out=$D/push-high-$level.jsonl
  [ -f $out ] && continue
  seeds=$(python3 -c "
import json, gzip
rs = [json.loads(l) for l in gzip.open('results/risk/final/study/results.jsonl.gz', 'rt')]
print(' '.join(str(r['seed']) for r in rs if r['scenario'] == 'push-high'
               and r['level'] == '$level' and any((s or 0) > 0 for s in r['unsafe_shares'])))")
  printf "%s\n" $seeds | xargs -P 2 -I{} sh -c ".venv/bin/tamp episode --scenario push-high \
    --seed {} --planner tampc --uncertainty $level $SETTINGS --json >> $out.part" \
    || true  # a failed episode exits 1; its record is written
  mv $out.part $out
done
