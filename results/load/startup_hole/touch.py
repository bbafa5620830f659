"""What first touching memory costs on this VM: allocate and fill MB megabytes (numpy),
REPEATS times, SLEEP seconds apart, and print each first touch (s, and µs per 4 kB page)
beside a second pass over the same pages. Freed memory goes back to the kernel, which
hands free blocks back to the host after a while (page reporting), so a first touch may
fault through to the host again.

    python results/load/startup_hole/touch.py MB REPEATS SLEEP
"""

from __future__ import annotations

import sys
import time

import numpy as np


def main(mb: int, repeats: int, sleep_s: float) -> None:
    """One line per allocation."""
    for i in range(repeats):
        t0 = time.perf_counter()
        a = np.ones(mb * 2**20 // 8)
        t1 = time.perf_counter()
        a[:] = 2.0
        t2 = time.perf_counter()
        pages = a.nbytes / 4096
        when = f"{sleep_s:g} s after the last" if i else "the process's first"
        print(f"{mb} MB, {when}: first touch {1e3 * (t1 - t0):.0f} ms "
              f"({1e6 * (t1 - t0) / pages:.2f} µs/page), again {1e3 * (t2 - t1):.0f} ms",
              flush=True)
        del a
        time.sleep(sleep_s)


if __name__ == "__main__":
    main(int(sys.argv[1]), int(sys.argv[2]), float(sys.argv[3]))
