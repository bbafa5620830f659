"""Thread priority for the loops that stop the robot (no rclpy here): the UR5 driver's arm
and gripper loops, the sim bridge's physics thread, every node's executor thread and the
DDS threads behind them.

Linux niceness is per thread and a new thread inherits its creator's. So a node is built
at raised priority (`runner.run_node`): the DDS threads the middleware starts as the node
is made (receive, events, async writes) inherit it, and a safety loop never waits on a
lock held by a starved DDS thread (seen under load: the bridge's physics thread stalled
0.33 s, its DDS threads at niceness 0). The planner and the driver then lower
themselves back (`restore_priority`) once their node exists, so their own threads (the
planner's rollouts, the NatNet client, whose loops must not run above Motive and the rest
of the machine) start at normal priority, and only the loops that stop the robot raise
themselves. The sim bridge stays raised whole: it stands in for the robot, and a thread
of its own at normal priority holding the GIL would hold its physics thread up.
"""

from __future__ import annotations

import os
import threading

SAFETY_NICE = -10  #: niceness of the threads that stop the robot (Linux; needs CAP_SYS_NICE)
_BASE = os.getpriority(os.PRIO_PROCESS, 0) if hasattr(os, "getpriority") else 0


def _set(nice: int) -> int:
    tid = threading.get_native_id()
    try:
        os.setpriority(os.PRIO_PROCESS, tid, nice)
    except (OSError, AttributeError):
        pass
    try:
        return os.getpriority(os.PRIO_PROCESS, tid)
    except (OSError, AttributeError):
        return 0


def raise_priority(nice: int = SAFETY_NICE) -> int:
    """Give the calling thread the niceness `nice`, so a busy machine (Motive, a viewer, a
    browser beside the stack) cannot starve the loop that stops the robot. Returns the
    niceness it runs at: `nice`, or its old one where the system refuses (an unprivileged
    user without CAP_SYS_NICE or a matching RLIMIT_NICE)."""
    return _set(nice)


def restore_priority() -> int:
    """Put the calling thread back at the process's niceness at start (threads it makes
    from now on inherit that); returns the niceness it runs at."""
    return _set(_BASE)
