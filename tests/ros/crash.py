"""Helpers of the crash matrix (tests/ros/test_crash_matrix.py and the UR5 driver's cases in
tests/ros/test_ur5_driver.py): find a process of a running bringup, kill it at a phase of the
episode, and read what its recording kept."""

from __future__ import annotations

import math
import os
import signal
import time
from collections import Counter
from pathlib import Path

from tamp_planner.recording import Recording

#: how each process of a bringup is found among its children (a cmdline substring)
PROCESSES = {"recorder": "tamp_bringup.record", "bridge": "tamp-sim-bridge",
             "planner": "tamp-planner-node", "driver": "tamp-ur5-driver"}
#: the name bringup gives each in "NAME died (...)"
NAMED = {"recorder": "recorder", "bridge": "tamp-sim-bridge", "planner": "tamp-planner-node",
         "driver": "tamp-ur5-driver"}
SIGNALS = {"KILL": signal.SIGKILL, "TERM": signal.SIGTERM}
#: m/s: the gripper pushes above MOVING, is still below STILL. STILL is a sixth of the
#: slowest push (0.03 m/s): a settling object in contact nudges the servo-held gripper at
#: 1-2 mm/s after its command has gone to zero.
MOVING, STILL = 0.01, 5e-3


def child_pid(parent: int, process: str, timeout_s: float = 30.0) -> int:
    """The pid of bringup's child `process` (a key of PROCESSES)."""
    needle = PROCESSES[process].encode()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        for pid in os.listdir("/proc"):
            if not pid.isdigit():
                continue
            try:
                stat = Path(f"/proc/{pid}/stat").read_text()
                cmdline = Path(f"/proc/{pid}/cmdline").read_bytes()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == parent and needle in cmdline:
                return int(pid)
        time.sleep(0.05)
    raise AssertionError(f"no {process} under bringup {parent}")


def wait_phase(speed, when: str, timeout_s: float = 90.0) -> None:
    """Wait for a phase of the episode, from speed() (the gripper's latest speed, m/s, or
    None before the first sample): 'push' while it pushes; 'settle' once it has pushed
    and stands still again (the objects settle and the planner decides)."""
    deadline = time.monotonic() + timeout_s
    pushed = False
    while time.monotonic() < deadline:
        v = speed()
        if v is not None and v > MOVING:
            if when == "push":
                return
            pushed = True
        if when == "settle" and pushed and v is not None and v < STILL:
            return
        time.sleep(0.005)
    raise AssertionError(f"no {when} phase within {timeout_s} s")


def decode(mcap: Path) -> tuple[Counter, bool]:
    """(messages decoded per topic, whether the file ended early) of a recording."""
    counts: Counter = Counter()
    recording = Recording(mcap)
    for topic, _, _ in recording.messages():
        counts[topic] += 1
    return counts, recording.truncated


def still_from(samples: list[tuple[float, float]], since: float) -> float | None:
    """The arrival time at or after since from which every sample (arrival, m/s) is still;
    None if the last one moves."""
    after = [(t, v) for t, v in samples if t >= since]
    if not after or after[-1][1] >= STILL:
        return None
    moving = [t for t, v in after if v >= STILL]
    return since if not moving else next(t for t, _ in after if t > moving[-1])


def planar_speed(velocity) -> float:
    """|(vx, vy)| of a joint-state velocity (m/s)."""
    return math.hypot(velocity[0], velocity[1])
