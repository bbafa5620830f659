"""The recordings of results/calibration/run.sh's first part, but in-process: push-high on
evaluation seeds 100000-100009 with a true b (the planner at medium), recorded as the
recorder would (tests/core/test_calibrate.py's `_record`: poses every physics step, at
their capture times). Then `tamp calibrate DIR/*.mcap`. docs/calibration.md compares its b
with the bringup runs'.

Usage, from the repository root:
    .venv/bin/python results/calibration/inprocess.py 0.05 runs/calibration/inprocess005
    .venv/bin/tamp calibrate runs/calibration/inprocess005/*.mcap
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, "tests/core")
import test_calibrate  # noqa: E402

if __name__ == "__main__":
    true_b, out = float(sys.argv[1]), Path(sys.argv[2])
    out.mkdir(parents=True, exist_ok=True)
    for seed in range(100000, 100010):
        test_calibrate._record(out / f"push-high-{seed}.mcap", seed, true_b)
        print("recorded", seed, flush=True)
