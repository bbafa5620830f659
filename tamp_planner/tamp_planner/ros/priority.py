"""Thread priority for the loops that stop the robot (no rclpy here): the UR5 driver's arm
and gripper loops and the sim bridge's physics thread."""

from __future__ import annotations

import os
import threading

SAFETY_NICE = -10  #: niceness of the threads that stop the robot (Linux; needs CAP_SYS_NICE)


def raise_priority(nice: int = SAFETY_NICE) -> int:
    """Give the calling thread (Linux: niceness is per thread) the niceness `nice`, so a
    busy machine (Motive, a viewer, a browser beside the stack) cannot starve the loop that
    stops the robot. Returns the niceness it runs at: `nice`, or its old one where the
    system refuses (an unprivileged user without CAP_SYS_NICE or a matching RLIMIT_NICE)."""
    tid = threading.get_native_id()
    try:
        os.setpriority(os.PRIO_PROCESS, tid, nice)
    except (OSError, AttributeError):
        pass
    try:
        return os.getpriority(os.PRIO_PROCESS, tid)
    except (OSError, AttributeError):
        return 0
