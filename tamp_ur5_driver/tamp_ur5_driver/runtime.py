"""Small runtime pieces shared by the driver's loops (no ROS here): the latest command with
its age, retry back-off, a drift-free loop rate, capture-time stamps and health reports.

Times: `time.monotonic()` for ages and pacing, `time.time()` (wall, as ROS stamps) for
stamps.
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

Clock = Callable[[], float]

OK, WARN, ERROR = 0, 1, 2  #: health levels, as diagnostic_msgs/DiagnosticStatus


class Latch:
    """The latest value with its monotonic arrival time and a sequence number; thread-safe."""

    def __init__(self, clock: Clock = time.monotonic) -> None:
        self._clock = clock
        self._lock = threading.Lock()
        self._value: object = None
        self._t = -math.inf
        self.seq = 0

    def set(self, value: object) -> None:
        """Store value, stamped now."""
        with self._lock:
            self._value, self._t = value, self._clock()
            self.seq += 1

    def get(self, max_age_s: float) -> tuple[object, int] | None:
        """(value, sequence number) if it arrived within max_age_s (s), else None."""
        with self._lock:
            if self._clock() - self._t > max_age_s:
                return None
            return self._value, self.seq

    def age(self) -> float:
        """Seconds since the last value (inf if none)."""
        with self._lock:
            return self._clock() - self._t


class Backoff:
    """Retry delays: first, doubling each failure up to most (s); reset() after a success."""

    def __init__(self, first: float = 0.25, most: float = 2.0) -> None:
        self.first, self.most = first, most
        self.failures = 0

    def next_delay(self) -> float:
        """The delay before the next attempt, counting this failure."""
        self.failures += 1
        return min(self.most, self.first * 2 ** (self.failures - 1))

    def reset(self) -> None:
        """Connected: start again from the first delay next time."""
        self.failures = 0


class Rate:
    """Paces a loop at hz from one anchor (no drift); when a cycle is late by more than a
    period it re-anchors instead of bursting, and counts the overrun."""

    def __init__(self, hz: float, clock: Clock = time.monotonic) -> None:
        self.period = 1.0 / hz
        self._clock = clock
        self._next = clock() + self.period
        self.overruns = 0

    def sleep(self, stop: threading.Event) -> bool:
        """Wait for the next cycle; False if stop was set meanwhile."""
        delay = self._next - self._clock()
        if delay < -self.period:
            self.overruns += 1
            self._next = self._clock()
        elif delay > 0 and stop.wait(delay):
            return False
        self._next += self.period
        return not stop.is_set()


class CaptureClock:
    """Maps a source clock (Motive's frame timestamps, RTDE's controller time; s) to wall time.

    The offset wall - source is the smallest (arrival - latency - source) seen over the last
    window_s, where latency is what the source reports it spent after capture: stamps come
    out smooth, on the capture instant, late only by the smallest transport delay. A source
    clock that jumps back (restart) starts the estimate afresh.
    """

    def __init__(self, window_s: float = 5.0) -> None:
        self.window_s = window_s
        self._samples: deque[tuple[float, float]] = deque()  #: (arrival, offset), offsets rising
        self._last_source = -math.inf

    def stamp(self, source_s: float, arrival_wall_s: float, latency_s: float = 0.0) -> float:
        """Wall time (s) of the capture at source time source_s that arrived at
        arrival_wall_s after latency_s of processing at the source."""
        if source_s < self._last_source:
            self._samples.clear()
        self._last_source = source_s
        offset = arrival_wall_s - latency_s - source_s
        while self._samples and self._samples[-1][1] >= offset:
            self._samples.pop()
        self._samples.append((arrival_wall_s, offset))
        while self._samples[0][0] < arrival_wall_s - self.window_s:
            self._samples.popleft()
        return source_s + self._samples[0][1]


@dataclass
class Health:
    """One part's state for the diagnostics: level (OK/WARN/ERROR), message, key values."""

    name: str
    level: int = WARN
    message: str = "starting"
    values: dict[str, str] = field(default_factory=dict)
    lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def set(self, level: int, message: str, **values: object) -> bool:
        """Update; True if the level or message changed (worth publishing at once)."""
        with self.lock:
            changed = (level, message) != (self.level, self.message)
            self.level, self.message = level, message
            self.values.update({k: str(v) for k, v in values.items()})
            return changed

    def snapshot(self) -> tuple[int, str, dict[str, str]]:
        """(level, message, values) as of now."""
        with self.lock:
            return self.level, self.message, dict(self.values)
