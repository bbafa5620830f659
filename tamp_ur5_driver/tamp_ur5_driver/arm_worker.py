"""The arm worker: a child process that owns ur_rtde and answers one request at a time.

Why a process of its own: ur_rtde's Python bindings keep the GIL while they block (the
constructors' handshakes, speedStop waiting for the controller, reads on a silent
socket), so in the driver's process they would freeze the ROS executor and every other
thread. Here a stuck call freezes only this process, which the driver then kills (its
sockets close, and the robot's RTDE watchdog stops the arm) and replaces.

Requests and replies are pickled tuples over a socketpair (multiprocessing Connection):
  ("connect", host, rate_hz)              -> ("ok", state)   RTDEReceive + RTDEControl
  ("watchdog", min_frequency_hz)          -> ("ok" | "refused", state)   setWatchdog
  ("speedl", xd, acceleration)            -> ("ok" | "refused", state)
  ("stop", deceleration)                  -> ("ok" | "refused", state)   speedStop
  ("kick",)                               -> ("ok" | "refused", state)   kickWatchdog
  ("state",)                              -> ("ok", state)
  ("close",)                              -> ("ok", None)   speedStop, stopScript, disconnect
Any exception comes back as ("error", text). `state` is a dict: see `read_state`.
The worker exits when the driver closes the connection or dies (PR_SET_PDEATHSIG).
Run: python -m tamp_ur5_driver.arm_worker FD
"""

from __future__ import annotations

import ctypes
import signal
import sys
import time
from multiprocessing.connection import Connection

#: RTDE outputs the driver reads (robot state and tool)
VARIABLES = ["timestamp", "actual_TCP_pose", "actual_TCP_speed", "robot_mode", "safety_mode",
             "safety_status_bits", "runtime_state", "robot_status_bits"]


def _die_with_parent() -> None:
    """Linux: get SIGKILL when the driver process dies, whatever it was doing."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


class Arm:
    """The two ur_rtde interfaces of one connection to the controller."""

    def __init__(self, host: str, rate_hz: float) -> None:
        import rtde_control
        import rtde_receive

        self.receive = rtde_receive.RTDEReceiveInterface(host, rate_hz, VARIABLES)
        self.control = rtde_control.RTDEControlInterface(host, rate_hz)

    def read_state(self) -> dict:
        """The latest RTDE sample and the connection state."""
        r = self.receive
        return {"read_wall": time.time(), "timestamp": r.getTimestamp(),
                "tcp_pose": list(r.getActualTCPPose()), "tcp_speed": list(r.getActualTCPSpeed()),
                "robot_mode": r.getRobotMode(), "safety_mode": r.getSafetyMode(),
                "safety_status_bits": r.getSafetyStatusBits(),
                "runtime_state": r.getRuntimeState(), "robot_status_bits": r.getRobotStatus(),
                "connected": bool(r.isConnected() and self.control.isConnected())}

    def close(self) -> None:
        """Stop the tool, end the control script and disconnect."""
        try:
            if self.control.isConnected():
                self.control.speedStop(2.0)
                self.control.stopScript()
        finally:
            self.control.disconnect()
            self.receive.disconnect()


def handle(arm: Arm | None, request: tuple) -> tuple[Arm | None, tuple]:
    """Carry out one request; returns the (possibly new) arm and the reply."""
    op = request[0]
    if op == "connect":
        if arm is not None:
            arm.close()
        arm = Arm(*request[1:])
        return arm, ("ok", arm.read_state())
    if arm is None:
        return arm, ("error", "not connected")
    if op == "close":
        arm.close()
        return None, ("ok", None)
    done = True
    if op == "speedl":
        done = arm.control.speedL(list(request[1]), float(request[2]), 0.0)
    elif op == "stop":
        done = arm.control.speedStop(float(request[1]))
    elif op == "kick":
        done = arm.control.kickWatchdog()
    elif op == "watchdog":
        done = arm.control.setWatchdog(float(request[1]))
    elif op != "state":
        return arm, ("error", f"unknown request {op!r}")
    return arm, ("ok" if done else "refused", arm.read_state())


def serve(conn: Connection) -> None:
    """Answer requests until the connection closes."""
    arm: Arm | None = None
    while True:
        try:
            request = conn.recv()
        except (EOFError, OSError):
            return
        try:
            arm, reply = handle(arm, request)
        except Exception as exc:  # every failure goes back to the driver
            reply = ("error", f"{type(exc).__name__}: {exc}")
        conn.send(reply)


def main(argv: list[str]) -> int:
    """Entry point: serve on the inherited socket fd argv[1]."""
    _die_with_parent()
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the driver stops us, not Ctrl-C
    serve(Connection(int(argv[1])))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
