"""What the planner knows of the world from pose streams: health, rest, and a state.

Pure logic, no ROS: the planner node feeds it poses with their receive times (node clock,
seconds); tests feed it numbers. A body is healthy when its last pose is finite and
younger than `max_age_s`; the scene is at rest when no body's speed over the last
`rest_window_s` exceeds `rest_tolerance_m / rest_window_s` (1.3 cm/s; 10x that in rad/s
for yaw). The speed is the least-squares slope of the window's samples, and the limit
grows by two standard errors of that slope, estimated from the samples' scatter about
the line: motion capture with millimetres of noise (a real volume, reality `lab`) would
otherwise never look still (its peak-to-peak jitter alone exceeds 2 mm).
"""

from __future__ import annotations

import math
import threading
from collections import deque
from dataclasses import dataclass

import numpy as np

#: Motion capture older than this is stale (s). From the ROS issue: 0.2 s.
MAX_AGE_S = 0.2
#: Rest detection window (s) and tolerance (m); 2 mm in 0.15 s is 1.3 cm/s. chosen.
REST_WINDOW_S = 0.15
REST_TOLERANCE_M = 0.002


@dataclass(frozen=True)
class Sample:
    """One pose of a body: receive time (s), position (m) and yaw (rad)."""

    t: float
    x: float
    y: float
    z: float
    yaw: float

    def finite(self) -> bool:
        """No NaN or infinity in the pose."""
        return all(math.isfinite(v) for v in (self.x, self.y, self.z, self.yaw))


def still(t: np.ndarray, x: np.ndarray, limit: float) -> bool:
    """Whether samples x (n, k) at times t (n,) (s) move slower than `limit` (units/s) in
    every column: the least-squares slope within limit plus two of its standard errors."""
    t0 = t - t.mean()
    spread = float(t0 @ t0)
    if len(t) < 3 or spread <= 0.0:
        return bool(np.ptp(x, axis=0).max() <= limit * max(float(np.ptp(t)), 1e-9))
    centred = x - x.mean(axis=0)
    slope = (t0 @ centred) / spread
    resid = centred - np.outer(t0, slope)
    se = np.sqrt((resid**2).sum(axis=0) / (len(t) - 2) / spread)
    return bool(np.all(np.abs(slope) <= limit + 2.0 * se))


class Observer:
    """Latest poses of named bodies with a short history per body; thread-safe (the node
    updates it from its executor thread and reads it from the episode loop)."""

    def __init__(self, bodies: list[str], max_age_s: float = MAX_AGE_S,
                 rest_window_s: float = REST_WINDOW_S,
                 rest_tolerance_m: float = REST_TOLERANCE_M) -> None:
        self.bodies = list(bodies)
        self.max_age_s, self.rest_window_s = max_age_s, rest_window_s
        self.rest_tolerance_m = rest_tolerance_m
        self._history: dict[str, deque[Sample]] = {b: deque(maxlen=512) for b in bodies}
        self._refused: dict[str, tuple[float, str]] = {}  #: body -> (t, why) of the last
        self.refused = dict.fromkeys(bodies, 0)  #: poses refused so far, per body
        self._lock = threading.Lock()

    def update(self, body: str, sample: Sample) -> None:
        """Record a pose; samples of unknown bodies are ignored."""
        history = self._history.get(body)
        if history is None:
            return
        with self._lock:
            if history and sample.t < history[-1].t:
                history.clear()  # time jumped back (a replay restarted, or sim time reset)
            history.append(sample)

    def refuse(self, body: str, t: float, why: str) -> None:
        """A pose of body that arrived at t (s) and cannot be used (`why`): counted, and
        `problem` reports it until a good pose of that body comes."""
        if body not in self._history:
            return
        with self._lock:
            self._refused[body] = (t, why)
            self.refused[body] += 1

    def latest(self, body: str) -> Sample | None:
        """The last pose of a body, or None if none has come."""
        with self._lock:
            history = self._history[body]
            return history[-1] if history else None

    def _window(self, body: str, start: float) -> tuple[float | None, list[Sample]]:
        """(time of the oldest kept sample, samples at or after start) of a body."""
        with self._lock:
            history = self._history[body]
            oldest = history[0].t if history else None
            return oldest, [s for s in history if s.t >= start]

    def problem(self, now: float) -> str | None:
        """Why the observations cannot be trusted now, or None if every body is healthy."""
        for body in self.bodies:
            last = self.latest(body)
            with self._lock:
                refused = self._refused.get(body)
            if refused is not None and (last is None or refused[0] >= last.t):
                return f"pose of {body} refused: {refused[1]}"
            if last is None:
                return f"no pose of {body} yet"
            if not last.finite():
                return f"pose of {body} is not finite"
            age = now - last.t
            if age > self.max_age_s:
                return f"pose of {body} is stale ({age:.2f} s old)"
        return None

    def at_rest(self, now: float, bodies: list[str] | None = None) -> bool:
        """True if the bodies barely moved within the last rest window (needs a full window)."""
        for body in bodies or self.bodies:
            oldest, recent = self._window(body, now - self.rest_window_s)
            if oldest is None or oldest > now - self.rest_window_s * 0.9 or len(recent) < 2:
                return False
            t = np.array([s.t for s in recent])
            xy = np.array([[s.x, s.y] for s in recent])
            yaw = np.unwrap([s.yaw for s in recent])[:, None]
            limit = self.rest_tolerance_m / self.rest_window_s
            if not (still(t, xy, limit) and still(t, yaw, 10 * limit)):
                return False
        return True

    def planar(self, body: str) -> tuple[float, float, float]:
        """(x, y, yaw) of a body's latest pose."""
        s = self.latest(body)
        if s is None:
            raise KeyError(f"no pose of {body}")
        return s.x, s.y, s.yaw
