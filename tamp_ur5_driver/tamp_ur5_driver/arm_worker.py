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
The preflight check (preflight.py) connects without moving anything:
  ("receive", host, rate_hz)              -> ("ok", state)   RTDEReceive alone (read-only)
  ("control",)                            -> ("ok", state)   RTDEControl on top: ur_rtde uploads
                                                             its control script, which waits
  ("stop_script",)                        -> ("ok", state)   stopScript alone (it never moved)
  ("sample", seconds)                     -> ("ok", [s, ...])   the distinct RTDE timestamps
                                                             (controller s) seen meanwhile
  ("dashboard", host, [query, ...])       -> ("ok", {query: answer})   read-only queries only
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

#: the dashboard server's queries the preflight may ask (none of them changes anything)
DASHBOARD_QUERIES = ("polyscopeVersion", "robotmode", "safetymode", "running", "programState")
SAMPLE_POLL_S = 0.0005  #: how often ("sample", ...) reads the RTDE timestamp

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
    """The two ur_rtde interfaces of one connection to the controller (control=False: the
    receive interface alone, until `add_control`)."""

    def __init__(self, host: str, rate_hz: float, control: bool = True) -> None:
        import rtde_receive

        self.host, self.rate_hz = host, rate_hz
        self.receive = rtde_receive.RTDEReceiveInterface(host, rate_hz, VARIABLES)
        self.control = None
        if control:
            self.add_control()

    def add_control(self) -> None:
        """Open the control interface: ur_rtde uploads its control script, which then runs
        waiting for commands (it moves nothing by itself)."""
        import rtde_control

        self.control = rtde_control.RTDEControlInterface(self.host, self.rate_hz)

    def sample(self, seconds: float) -> list[float]:
        """The distinct RTDE timestamps (controller s) seen while polling for seconds."""
        stamps: list[float] = []
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            t = self.receive.getTimestamp()
            if not stamps or t != stamps[-1]:
                stamps.append(t)
            time.sleep(SAMPLE_POLL_S)
        return stamps

    def read_state(self) -> dict:
        """The latest RTDE sample and the connection state."""
        r = self.receive
        return {"read_wall": time.time(), "timestamp": r.getTimestamp(),
                "tcp_pose": list(r.getActualTCPPose()), "tcp_speed": list(r.getActualTCPSpeed()),
                "robot_mode": r.getRobotMode(), "safety_mode": r.getSafetyMode(),
                "safety_status_bits": r.getSafetyStatusBits(),
                "runtime_state": r.getRuntimeState(), "robot_status_bits": r.getRobotStatus(),
                "connected": bool(r.isConnected() and (self.control is None
                                                      or self.control.isConnected()))}

    def close(self) -> None:
        """Stop the tool, end the control script and disconnect."""
        try:
            if self.control is not None and self.control.isConnected():
                self.control.speedStop(2.0)
                self.control.stopScript()
        finally:
            if self.control is not None:
                self.control.disconnect()
            self.receive.disconnect()


def dashboard(host: str, queries: list[str]) -> dict[str, object]:
    """Ask the dashboard server (port 29999) read-only queries (DASHBOARD_QUERIES)."""
    import dashboard_client

    refused = [q for q in queries if q not in DASHBOARD_QUERIES]
    if refused:
        raise ValueError(f"not a read-only dashboard query: {refused[0]!r}")
    client = dashboard_client.DashboardClient(host)
    client.connect()
    try:
        return {q: getattr(client, q)() for q in queries}
    finally:
        client.disconnect()


def handle(arm: Arm | None, request: tuple) -> tuple[Arm | None, tuple]:
    """Carry out one request; returns the (possibly new) arm and the reply."""
    op = request[0]
    if op in ("connect", "receive"):
        if arm is not None:
            arm.close()
        arm = Arm(*request[1:3], control=op == "connect")
        return arm, ("ok", arm.read_state())
    if op == "dashboard":
        return arm, ("ok", dashboard(request[1], list(request[2])))
    if arm is None:
        return arm, ("error", "not connected")
    if op == "close":
        arm.close()
        return None, ("ok", None)
    if op == "control":
        arm.add_control()
        return arm, ("ok", arm.read_state())
    if op == "stop_script":
        done = arm.control is not None and arm.control.stopScript() is not False
        return arm, ("ok" if done else "refused", arm.read_state())
    if op == "sample":
        return arm, ("ok", arm.sample(float(request[1])))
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
