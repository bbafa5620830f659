#!/bin/bash
# Issue 26: is push-changing's rise in actions with the repair at rest (eval/final 12.7 and
# eval/rest-only 12.4 against eval/before 10.4) the setting's, or the episodes' sensitivity?
# The same 30 evaluation seeds and the same two settings as eval.sh, in a reality that
# differs from `exact` only by 0.3 mm of motion-capture noise (perturb/submm.yaml).
# `.venv/bin/python results/lookahead/rest/perturb.py` compares them with eval/ (-> perturb.txt).
set -e
cd "$(dirname "$0")/../../.."
. results/sweeplib.sh
D=results/lookahead/rest
P=$D/perturb
start_load_log $P
for entry in ${SETTINGS:-final before:lookahead_at_rest=false,lookahead_reevaluate_top=0}; do
  setting "$entry"
  tampc_cell "$P/$name" push-changing:30 100000 2 $D/bench.json "${sets[@]}" \
    --realities $P/submm.yaml
done
