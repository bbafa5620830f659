# Shared by the study scripts (source it from the repository root): the load log and the
# bench throughput a study's report needs, and its results kept compressed in git.
T=.venv/bin/tamp

# start_load_log DIR: append "epoch load1 busy%" every LOAD_EVERY s (30 unless set) to
# DIR/load.txt (busy%: all cores, this sweep's own workers included) until the calling
# script exits; each sample goes to the load.txt of the cell being swept as well (the one
# `cell_in_passes` names in DIR/.load-cell), so that a kept cell carries its own samples.
start_load_log() {
  local log="$1/load.txt" every=${LOAD_EVERY:-30}
  LOAD_CELL_MARK="$1/.load-cell"
  rm -f "$LOAD_CELL_MARK"
  ( read -r _ u n s i w x y _ < /proc/stat; prev=$((u + n + s + x + y)); prev_all=$((prev + i + w))
    while sleep "$every"; do
      read -r _ u n s i w x y _ < /proc/stat; busy=$((u + n + s + x + y)); all=$((busy + i + w))
      line="$(date +%s) $(cut -d' ' -f1 /proc/loadavg) $(( 100 * (busy - prev) / (all - prev_all + 1) ))"
      echo "$line" >> "$log"
      cell=$(cat "$LOAD_CELL_MARK" 2>/dev/null || true)
      if [ -n "$cell" ] && [ "$cell" != "$1" ] && [ -d "$cell" ]; then echo "$line" >> "$cell/load.txt"; fi
      prev=$busy; prev_all=$all
    done ) &
  LOAD_LOG_PID=$!
  trap 'kill $LOAD_LOG_PID 2>/dev/null; rm -f "$LOAD_CELL_MARK"' EXIT
}

# resume DIR: the committed results.jsonl.gz back as the results.jsonl a sweep appends to.
resume() {
  if [ -f "$1/results.jsonl.gz" ] && [ ! -f "$1/results.jsonl" ]; then
    gunzip -c "$1/results.jsonl.gz" > "$1/results.jsonl"
  fi
}

# keep DIR: compress DIR/results.jsonl for git and note the commit that produced it.
keep() {
  gzip -n -c "$1/results.jsonl" > "$1/results.jsonl.gz"
  git rev-parse HEAD > "$1/commit.txt"
}

# bench DIR WORKLOADS: the unloaded throughput (tamp bench --json) once, before the sweep.
bench() {
  if [ ! -f "$1/bench.json" ]; then
    $T bench --json --repeats 3 --workloads "$2" > "$1/bench.json.part"
    mv "$1/bench.json.part" "$1/bench.json"
  fi
}

# cell DIR SWEEP_ARGS...: one `tamp sweep SWEEP_ARGS --out DIR`, resumed where it stopped
# and skipped once kept (a committed results.jsonl.gz with its commit.txt).
cell() {
  cell_in_passes "$1" 0 0 "${@:2}"
}

# cell_in_passes DIR STEP SCENES SWEEP_ARGS...: `cell` in passes of STEP seeds, each pass
# --scenes STEP, 2*STEP, ... up to SCENES (the last exactly SCENES), so that a sweep stopped
# partway holds every planner and level to within one pass (the grid is planner-major).
# STEP 0: one pass, SWEEP_ARGS giving --scenes. Under a load log, DIR gets its samples.
cell_in_passes() {
  local out=$1 step=$2 scenes=$3 n; shift 3
  [ -f "$out/results.jsonl.gz" ] && [ -f "$out/commit.txt" ] && return
  resume "$out"
  if [ -n "${LOAD_CELL_MARK:-}" ]; then echo "$out" > "$LOAD_CELL_MARK"; fi
  if [ "$step" -eq 0 ]; then
    $T sweep "$@" --out "$out"
  else
    for n in $(seq "$step" "$step" $((scenes - 1))) "$scenes"; do
      $T sweep "$@" --scenes "$n" --out "$out"
    done
  fi
  keep "$out"
  if [ -n "${LOAD_CELL_MARK:-}" ]; then rm -f "$LOAD_CELL_MARK"; fi
}

# setting ENTRY [FLAG]: a study script's setting, NAME or NAME:PARAM=VALUE,PARAM=VALUE, into
# $name and the array sets (FLAG PARAM=VALUE for each; FLAG --set unless given, e.g. --param).
setting() {
  local params p
  name=${1%%:*}
  sets=()
  if [ "$1" != "$name" ]; then
    IFS=, read -ra params <<< "${1#*:}"
    for p in "${params[@]}"; do sets+=("${2:---set}" "$p"); done
  fi
}

# tampc_cell OUT TASK:SCENES FIRST_SEED WORKERS BENCH [SWEEP_ARGS...]: TAMPC at medium on
# TASK's SCENES scenes from FIRST_SEED into OUT (`cell`), its bench a copy of BENCH.
tampc_cell() {
  local out=$1 task=$2 first=$3 workers=$4 bench=$5; shift 5
  mkdir -p "$out"
  [ -f "$out/bench.json" ] || cp "$bench" "$out/bench.json"
  cell "$out" --scenarios "${task%:*}" --planners tampc --levels medium --scenes "${task#*:}" \
    --first-seed "$first" --workers "$workers" "$@"
}

# bench_beside FILE: append `tamp bench` of push-high's first decision (its table row) to
# FILE, for the machine's rate beside a wall-clock measurement.
bench_beside() {
  echo "tamp bench beside it: $($T bench --workloads tampc/push-high/first --repeats 3 \
    2>/dev/null | tail -1)" >> "$1"
}
