#!/bin/bash
# Does disk writeback stall the machine, and does it open the startup hole (docs/planner.md,
# "Beginning the first decision from the scene")? A copy of .venv (1.1 GB, the dirty data
# `make env` leaves) written back by `sync`:
#   1. beside tickers (probes.py tick: SCHED_FIFO, one pinned to each core, one plain) and
#      an fsync probe (probes.py fsync), 30 s;
#   2. mid-run of `make demo`'s bringup (push-high seed 1), RUNS times (3), alternating with
#      a quiet run; the largest command gap of each from its MCAP (gaps.py).
# out-writeback.txt. Run as root (chrt).
set -e
cd "$(dirname "$0")/../../.."
export AMENT_PREFIX_PATH=$PWD/.venv ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
D=results/load/startup_hole
O=$D/out-writeback.txt
P=".venv/bin/python $D/probes.py"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min) on $(nproc) cores, $(git rev-parse --short HEAD)" > $O
storm() { cp -a .venv "$tmp/copy"; }  # dirty data, written back by the next sync
sync; storm
taskset -c 0 chrt -f 50 $P tick core0 30 > "$tmp/t0" &
taskset -c 1 chrt -f 50 $P tick core1 30 > "$tmp/t1" &
$P tick plain 30 > "$tmp/t2" &
( sleep 5; sync ) &
$P fsync "$tmp/fsync" 30 | sed 's/^/during the sync: /' >> $O
wait
rm -rf "$tmp/copy"
echo "late wake-ups over 20 ms (ticker, monotonic s, ms):" >> $O
cat "$tmp/t0" "$tmp/t1" "$tmp/t2" | sort -k2 >> $O
for i in $(seq "${RUNS:-3}"); do
  for mode in storm quiet; do
    rm -rf "$tmp/copy" "$tmp/run.mcap"; sync
    if [ $mode = storm ]; then storm; ( sleep "${DELAY:-4}"; sync ) & fi
    .venv/bin/python bringup_scripts/bringup.py --robot sim --scenario push-high --seed 1 \
      --planner tampc --record "$tmp/run.mcap" --domain $((60 + i)) --json 2>/dev/null \
      | tail -1 > "$tmp/summary.json" || true
    wait
    echo "$mode $i: $(.venv/bin/python results/lookahead/process/gaps.py "$tmp/summary.json" "$tmp/run.mcap")" | tee -a $O
  done
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg) (1, 5, 15 min)" >> $O
