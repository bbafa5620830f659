"""The GIL knows no priorities: a 50 Hz ticker thread at niceness -10 (the planner's
command stream) beside a thread of the same process doing 2 ms of Python every 20 ms (an
episode loop), that thread at WORKER_NICE. Run beside busy loops at -10 (run.sh), the
ticker waits for the GIL whenever the other thread, starved by them, holds it. One line:
the ticks, the largest gap between two, the 99th percentile, and how many exceed 60 ms.

    python results/load/gil_priority/inversion.py WORKER_NICE SECONDS
"""

from __future__ import annotations

import os
import sys
import threading
import time


def _nice(n: int) -> None:
    os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), n)


def main(worker_nice: int, seconds: float) -> None:
    """Tick for `seconds` beside the worker; print the gaps."""
    stop = threading.Event()

    def worker() -> None:
        _nice(worker_nice)
        while not stop.is_set():
            t = time.perf_counter()
            while time.perf_counter() - t < 0.002:
                pass
            time.sleep(0.018)

    gaps: list[float] = []

    def ticker() -> None:
        _nice(-10)
        last = time.monotonic()
        while not stop.is_set():
            time.sleep(0.02)
            now = time.monotonic()
            gaps.append(now - last)
            last = now

    threading.Thread(target=worker, daemon=True).start()
    tick = threading.Thread(target=ticker)
    tick.start()
    time.sleep(seconds)
    stop.set()
    tick.join()
    gaps.sort()
    print(f"worker at niceness {worker_nice}: {len(gaps)} ticks, largest gap "
          f"{1e3 * gaps[-1]:.0f} ms, p99 {1e3 * gaps[int(0.99 * len(gaps))]:.0f} ms, "
          f"{sum(g > 0.06 for g in gaps)} over 60 ms")


if __name__ == "__main__":
    main(int(sys.argv[1]), float(sys.argv[2]))
