"""Where a TAMPC decision's time goes: one episode, timing each stage of every decision.
Prints, per stage, its calls (or, for the sampling stages, the outcomes it drew) and its
wall time (s): TAMPC._decide and TAMPC.reevaluate (whole decisions), the optimizer's
optimize and reevaluate, and the Q samples by the function that drew them
(evaluate_first_actions: successive halving; _confirm: confirmation samples; fallback).

Usage, from the repository root, with `tamp episode`'s arguments:
  .venv/bin/python results/risk/diagnosis/decision_profile.py episode --scenario push-low \\
    --seed 100000 --planner tampc --uncertainty medium
"""

from __future__ import annotations

import collections
import inspect
import sys
import time
from collections.abc import Callable

import tamp_planner.optimizer as optimizer
import tamp_planner.planners as planners
from tamp_planner.cli import main

STATS: dict[str, list[float]] = collections.defaultdict(lambda: [0, 0.0])


def _timed(cls: type, name: str, count: Callable[..., int] = lambda *a: 1,
           label: Callable[[], str] | None = None) -> None:
    """Replace cls.name with a version that adds its count and wall time to STATS."""
    original = getattr(cls, name)

    def timed(*args, **kwargs):
        key = label() if label else f"{cls.__name__}.{name}"
        t = time.perf_counter()
        out = original(*args, **kwargs)
        STATS[key][0] += count(*args)
        STATS[key][1] += time.perf_counter() - t
        return out

    setattr(cls, name, timed)


if __name__ == "__main__":
    _timed(planners.TAMPC, "_sample_first", count=lambda self, state, first, q: len(first) * q,
           label=lambda: "samples drawn by " + inspect.stack()[2].function)
    _timed(planners.TAMPC, "_decide")
    _timed(planners.TAMPC, "reevaluate")
    for cls in vars(optimizer).values():
        ours = isinstance(cls, type) and cls.__module__ == optimizer.__name__
        if ours and hasattr(cls, "reevaluate"):
            _timed(cls, "optimize")
            _timed(cls, "reevaluate")
    code = main(sys.argv[1:])
    for key, (n, t) in sorted(STATS.items(), key=lambda kv: -kv[1][1]):
        print(f"{key:45s} {int(n):8d}  {t:7.2f} s")
    sys.exit(code)
