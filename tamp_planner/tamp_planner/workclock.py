"""The clocks an episode's time limit can read, and the bench's unloaded throughput.

An episode's limit (180 s, Sec. 8.1) is on planning plus execution. Execution is
simulated time in-process (the same for the same seed); planning is what the robot waits
for its decisions, and that wait can be counted on one of two clocks:

* **wall** (`WALL`): the robot's waits as measured (`tamp_planner.lookahead`), so on a
  loaded machine the same episode plans slower and can time out where an idle one does
  not. A real robot's time is wall time: the ROS planner node reads this clock.
* **work** (`WORK`): each decision's physics steps at a reference rate (steps/s), in
  place of its wall-clock compute, charged as the in-process pipeline charges a wait: the
  steps prepared during the previous action count only where they outlast that action's
  execution, the rest (the repair on the observation, or all of a decision from scratch)
  in full (`work_wait`). Steps and execution are the same for the same seed, so the
  verdict is the same on any load. The rate is the bench's unloaded one (`bench_rates`,
  `rate_for`) or given.

`implied_wait` is the report's older estimate for records without the work clock: each
decision's wall wait scaled by its steps / rate over its wall compute. It leaves some load
in: a wait hidden behind execution on an idle machine shows in full once load stretches
the preparation past it.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .scenarios import family

if TYPE_CHECKING:
    from .records import Record

WALL, WORK = "wall", "work"
CLOCKS = (WALL, WORK)
BENCH_FILE = "bench.json"  #: a sweep directory's `tamp bench --json` (results/sweeplib.sh)


def check(clock: str, rate: float | None) -> None:
    """Raise ValueError unless `clock` is a clock and `rate` (steps/s) is None or finite and
    > 0, and given where the clock is WORK."""
    if clock not in CLOCKS:
        raise ValueError(f"time limit clock must be one of {', '.join(CLOCKS)}, got {clock!r}")
    if rate is not None and not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"work rate must be a finite number of steps/s > 0, got {rate}")
    if clock == WORK and rate is None:
        raise ValueError("the work clock needs a rate (steps/s)")


def charged(prepared_s: float, repair_s: float, execution_s: float,
            rest_s: float | None = None) -> float:
    """What the robot waits (s) in-process for a decision prepared in prepared_s (s, from
    the action's start) and repaired in repair_s (s), after an action of execution_s (s):
    what the preparation outlasts the action by, and the repair in full, begun at the
    observation at its end; or, repaired from an observation at rest rest_s (s) after the
    action began, what the repair, begun at rest or once prepared, outlasts the action by."""
    if rest_s is None:
        return max(0.0, prepared_s - execution_s) + repair_s
    return max(0.0, max(prepared_s, rest_s) + repair_s - execution_s)


def work_wait(steps: int, prepared_steps: int, execution_s: float, rate: float,
              rest_s: float | None = None) -> float:
    """One decision's wait (s) on the work clock at `rate` steps/s: of its `steps`, the
    `prepared_steps` simulated during the previous action (`execution_s` long; 0 for a
    decision from scratch) count only where they outlast it, the rest (the repair) in
    full; or, where the repair began at rest `rest_s` (s) after the action began
    (`lookahead_at_rest`), only where it outlasts the action too (`charged`)."""
    return charged(prepared_steps / rate, (steps - prepared_steps) / rate, execution_s, rest_s)


def rates_of(path: Path, threads: int = 1) -> dict[str, float]:
    """workload name -> physics steps per second on `threads` planning threads, from a
    `tamp bench --json` file ({} if there is none): 1, the 1-thread decisions; more, the
    decisions on every core, for the workloads benched on that many threads."""
    path = Path(path)
    if not path.exists():
        return {}
    workloads = json.loads(path.read_text())["workloads"]
    times = "one_thread_s" if threads == 1 else "decision_s"
    return {name: float(np.median(np.array(w["paired"]["steps"])
                                  / np.array(w["paired"][times])))
            for name, w in workloads.items()
            if "paired" in w and (threads == 1 or w.get("threads") == threads)}


def bench_rates(d: Path) -> dict[str, float]:
    """workload name -> 1-thread physics steps per second, from d/bench.json ({} if none)."""
    return rates_of(Path(d) / BENCH_FILE)


def rate_for(rates: dict[str, float], planner: str, scenario: str) -> float | None:
    """The bench throughput (steps/s) for a planner on a scenario: its own workload; else,
    on a scenario of push-high's family (one object), the same planner on push-high, then
    TAMPC on the scenario; else (clutter: its 6-10x costlier steps set it) TAMPC on the
    scenario only. None if the bench has none. The push-high proxy is approximate: a
    planner's rate differs from task to task (MPC's on the L ran at 1.3x its push-high
    rate), so a sweep benches its own scenario where it can."""
    same = family(scenario) == family("push-high")
    proxies = [f"{planner}/push-high/first"] if same else []
    for name in (f"{planner}/{scenario}/first", *proxies, f"tampc/{scenario}/first"):
        if name in rates:
            return rates[name]
    return None


def implied_wait(record: Record, rate: float) -> float:
    """The wait (s) of an episode at `rate` steps/s: each decision's wait scaled by its
    steps / rate over its wall-clock compute."""
    total = 0.0
    for wait, compute, steps in zip(record["decision_times_s"], record["decision_compute_s"],
                                    record["decision_steps"], strict=True):
        if compute > 0:
            total += wait * (steps / rate) / compute
    return total
