#!/bin/bash
# Issue 28 §3: the time limit on a clock that load cannot change (docs/results.md, "The
# time limit: which clock"). push-low, TAMPC at high, tuning seed 22, the centred prior
# with every candidate confirmed (risk_confirm_near_m=0): the loaded tuning run of
# results/risk/confirm-near/tune/0 (3 sweeps of 2 planning threads each on 2 cores) timed
# it out after 183 s. Here the same episode runs beside BUSY busy loops (default 2) on
# the wall clock, then on the work clock, both at the idle machine's rate for its 2
# threads (bench.json: a copy of results/risk/study/bench.json, `tamp bench` on the idle
# machine before that study). Records: RUN/wall.json, RUN/work.json; `uptime` before and
# after each: RUN/load.txt. BUSY_NICE and EPISODE_NICE (default 0): the loops' and the
# episodes' nice; CPUS (default all): the cores they all run on (taskset). Beside
# another's sweeps (load 5-9 on 2 cores) it ran as
#   RUN=nice0 BUSY_NICE=10 results/timelimit/run.sh                   # the episode at nice 0
#   RUN=nice10 BUSY_NICE=10 EPISODE_NICE=10 results/timelimit/run.sh  # and at nice 10
#   RUN=core0 BUSY_NICE=10 EPISODE_NICE=10 CPUS=0 CLOCKS=wall results/timelimit/run.sh
#   RUN=core0-busy6 BUSY=6 BUSY_NICE=10 EPISODE_NICE=10 CPUS=0 results/timelimit/run.sh
set -e
cd "$(dirname "$0")/../.."
D=results/timelimit
OUT=$D/${RUN:-default}
T=.venv/bin/tamp
mkdir -p "$OUT"
[ -f $D/bench.json ] || cp results/risk/study/bench.json $D/bench.json
ARGS=(--scenario push-low --planner tampc --uncertainty high --seed 22
      --set param_prior=results/risk/priors/centred.yaml --set risk_confirm_near_m=0
      --work-rate $D/bench.json --json)
PIN=()
if [ -n "${CPUS:-}" ]; then PIN=(taskset -c "$CPUS"); fi
PIDS=()
for _ in $(seq "${BUSY:-2}"); do
  "${PIN[@]}" nice -n "${BUSY_NICE:-0}" python3 -c 'while True: pass' &
  PIDS+=($!)
done
trap '[ ${#PIDS[@]} -eq 0 ] || kill "${PIDS[@]}"' EXIT
for clock in ${CLOCKS:-wall work}; do
  echo "$clock before: $(uptime)" >> "$OUT/load.txt"
  "${PIN[@]}" nice -n "${EPISODE_NICE:-0}" $T episode "${ARGS[@]}" --time-limit-clock "$clock" \
    > "$OUT/$clock.json" || true  # exit 1: the episode failed
  echo "$clock after: $(uptime)" >> "$OUT/load.txt"
done
