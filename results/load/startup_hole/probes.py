"""Two probes of the machine, for writeback.sh:
  tick NAME SECONDS   sleep 1 ms in a loop; print each wake-up over 20 ms late (as
                      "MONOTONIC_S GAP_MS"), then "ticks N". Run it pinned and SCHED_FIFO
                      on each core (taskset, chrt): what it misses, the whole core missed.
  fsync PATH SECONDS  append 4 kB and fsync, every 0.1 s; print the fsyncs' median and
                      largest latency (a recorder flushes and fsyncs every 0.5 s).
"""

from __future__ import annotations

import os
import sys
import time


def tick(name: str, seconds: float) -> None:
    """Print the ticker's late wake-ups (> 20 ms)."""
    end = time.monotonic() + seconds
    last, n = time.monotonic(), 0
    while (now := time.monotonic()) < end:
        if now - last > 0.02:
            print(f"{name} {last:.3f} {1e3 * (now - last):.1f}", flush=True)
        last, n = now, n + 1
        time.sleep(0.001)
    print(f"{name} ticks {n}", flush=True)


def fsync(path: str, seconds: float) -> None:
    """Print the fsync latencies' median and maximum."""
    fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_APPEND)
    lat = []
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        os.write(fd, b"y" * 4096)
        t0 = time.monotonic()
        os.fsync(fd)
        lat.append(time.monotonic() - t0)
        time.sleep(0.1)
    os.close(fd)
    lat.sort()
    print(f"{len(lat)} fsyncs: median {1e3 * lat[len(lat) // 2]:.1f} ms, largest "
          f"{1e3 * lat[-1]:.1f} ms, {sum(x > 0.1 for x in lat)} over 100 ms")


if __name__ == "__main__":
    {"tick": tick, "fsync": fsync}[sys.argv[1]](sys.argv[2], float(sys.argv[3]))
