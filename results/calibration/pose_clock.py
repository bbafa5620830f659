"""What the clock of the poses does to the replayed gripper path, in bringup recordings:
how late the tool poses arrived after their capture (log time minus header stamp, ms), and
per executed action the fastest command against the fastest replayed speed (`tamp
calibrate`'s finite differences, `calibrate._controls`) read on log times and on stamps.

Usage, from the repository root:
    .venv/bin/python results/calibration/pose_clock.py runs/calibration/true_b005/*.mcap
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from tamp_planner import calibrate
from tamp_planner.recording import Recording

H = 0.005  #: the replay's physics step (s)


def _fastest(run: calibrate.Run, t0: float, t1: float) -> float:
    return float(np.linalg.norm(calibrate._controls(run, t0, t1, H)[:, :2], axis=1).max())


def main(paths: list[Path]) -> None:
    late = []
    for path in paths:
        for topic, log_time, msg in Recording(path).messages():
            if topic == "/ur5/tool_pose":
                late.append(log_time * 1e-9 - calibrate._stamp(msg))
        on_stamps = calibrate.read_run(path, ["object"])
        stamp = calibrate._stamp
        calibrate._stamp = lambda msg: 0.0  # every series at its log times
        try:
            on_log = calibrate.read_run(path, ["object"])
        finally:
            calibrate._stamp = stamp
        for (t0, t1, moving), (s0, s1, _) in zip(calibrate.executed(on_log),
                                                 calibrate.executed(on_stamps), strict=True):
            print(f"{path.name}: command {max(np.linalg.norm(v[:2]) for v in moving):.3f} "
                  f"m/s, replayed on log times {_fastest(on_log, t0, t1):.3f}, on stamps "
                  f"{_fastest(on_stamps, s0, s1):.3f}")
    p5, p50, p95 = 1000 * np.percentile(late, [5, 50, 95])
    print(f"tool poses arrived {p5:.1f} / {p50:.1f} / {p95:.1f} ms after capture (5/50/95%)")


if __name__ == "__main__":
    main([Path(p) for p in sys.argv[1:]])
