"""Thread priority for the loops that stop the robot (no rclpy here): the UR5 driver's arm
and gripper loops, the sim bridge's physics thread, every node's executor thread and the
DDS threads behind them.

Linux niceness is per thread and a new thread inherits its creator's. So a node is built
at raised priority (`runner.run_node`): the DDS threads the middleware starts as the node
is made (receive, events, async writes) inherit it, and a safety loop never waits on a
lock held by a starved DDS thread (seen under load: the bridge's physics thread stalled
0.33 s, its DDS threads at niceness 0).

One niceness per GIL. A thread at normal priority that holds the GIL, starved by the
raised threads of the machine, holds every raised thread of its process back with it:
the GIL knows no priorities. A 50 Hz ticker at -10 beside a thread at 0 doing 2 ms of
Python every 20 ms, on 2 cores with two busy loops at -10 and a sweep beside them:
largest gap 72-106 ms, 6-25 over 60 ms in 15 s; with that thread at -10 too, 30-32 ms
and none (`results/load/gil_priority/run.sh`, docs/ros.md). So a process of the stack
runs at one niceness:
- the sim bridge and the UR5 driver are raised whole (the driver's motion-capture
  client too: its loop is light, and at normal priority it could hold the arm loop up);
- the planner node plans in a child process by default, which runs at normal priority
  (the node lowers itself back, `restore_priority`, before it starts it), and the node's
  own threads, the episode's included, run raised. Planning in the node's own process
  (`planner_process=false`) keeps the rollouts and the episode thread at normal
  priority, so that planning cannot starve the machine, with the inversion above;
- the recorder runs raised less (-5), from its start on.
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
