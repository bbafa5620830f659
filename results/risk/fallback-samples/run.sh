#!/bin/bash
# Issue 25: more samples in the fallback (risk_fallback_samples), or its options tried by
# value alone (risk_fallback_order=value; commit 31af54b), with and without recovery
# candidates (risk_recovery=2), on the 14 push-high tuning seeds at high whose episodes in
# results/risk/recovery/base entered the fallback (the only ones the fallback can change:
# the same 14 in recovery2). TAMPC with the centred prior. One JSON line per episode,
# two episodes at a time; resumable per file. Compare with results/risk/recovery/{base,recovery2}.
set -e
cd "$(dirname "$0")/../../.."
D=results/risk/fallback-samples
SEEDS="7 16 22 46 60 74 97 101 106 113 139 168 178 189"
run() {  # run NAME SETTINGS...
  local out=$D/$1.jsonl; shift
  [ -f $out ] && return
  printf "%s\n" $SEEDS | xargs -P 2 -I{} sh -c ".venv/bin/tamp episode --scenario push-high \
    --seed {} --planner tampc --uncertainty high \
    --set param_prior=results/risk/priors/centred.yaml $* --json >> $out.part" || true
  mv $out.part $out
}
run samples200 --set risk_fallback_samples=200
run samples200_recovery2 --set risk_fallback_samples=200 --set risk_recovery=2
run samples100_recovery2 --set risk_fallback_samples=100 --set risk_recovery=2
run order_value --set risk_fallback_order=value
run order_value_recovery2 --set risk_fallback_order=value --set risk_recovery=2
