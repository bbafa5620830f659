"""The arm loop: planar commands in, speedL out at the controller rate (no ROS here).

Every controller cycle (125 Hz on a CB3) the loop sends one request to the arm worker
(arm_worker.py, the process that owns ur_rtde) and gets the robot's state back:
- a fresh command (< 0.1 s old): shaped by the safety limits, turned into a base-frame
  speedL with the TCP height and tilt held;
- no command for 0.1 s: speedStop once, then watchdog kicks until commands resume;
- any error with the connection up: speedStop, report, carry on;
- robot or safety mode not fit to move (protective stop, e-stop, not RUNNING, TCP away
  from its calibrated pushing pose): speedStop and a latched fault that ends the loop;
- the connection lost (worker reports it, a request times out, the RTDE clock stalls,
  the worker dies): the worker is killed, which closes its sockets so that the armed RTDE
  watchdog stops the robot; report; reconnect with back-off; never raise.
"""

from __future__ import annotations

import math
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from multiprocessing.connection import Connection

from tamp_planner.ros.priority import raise_priority

from .calibration import Calibration
from .kinematics import ToolState, hold_error, speedl_vector, tool_state
from .limits import Shaper
from .runtime import (
    ERROR,
    OK,
    WARN,
    Backoff,
    CaptureClock,
    Health,
    Latch,
    Rate,
)

SILENCE_S = 0.1  #: no command for this long: stop (docs/ros.md: the nodes)
CONNECT_TIMEOUT_S = 15.0  #: ur_rtde's handshake and script upload
CALL_TIMEOUT_S = 0.5  #: one cycle's request; speedStop may take a braking time longer
STALL_S = 0.5  #: the RTDE timestamp not advancing for this long: connection lost
ROBOT_RUNNING = 7
SAFETY_OK = {1: "NORMAL", 2: "REDUCED"}
SAFETY_NAMES = {3: "PROTECTIVE_STOP", 4: "RECOVERY", 5: "SAFEGUARD_STOP",
                6: "SYSTEM_EMERGENCY_STOP", 7: "ROBOT_EMERGENCY_STOP", 8: "VIOLATION",
                9: "FAULT", 12: "AUTOMATIC_MODE_SAFEGUARD_STOP",
                13: "SYSTEM_THREE_POSITION_ENABLING_STOP"}
PROTECTIVE_STOP_BIT = 1 << 2


class ArmLost(Exception):
    """The connection to the controller (or to the worker) is gone."""


class ArmFault(Exception):
    """The robot must not move: the run has to stop."""


class WorkerLink:
    """The driver's end of the arm worker: spawn, request with a deadline, kill."""

    def __init__(self) -> None:
        ours, theirs = socket.socketpair()
        self.proc = subprocess.Popen([sys.executable, "-m", "tamp_ur5_driver.arm_worker",
                                      str(theirs.fileno())], pass_fds=(theirs.fileno(),))
        theirs.close()
        self.conn = Connection(ours.detach())

    def call(self, request: tuple, timeout_s: float) -> tuple[str, object]:
        """Send a request, wait for its reply; ArmLost on timeout or a dead worker."""
        try:
            self.conn.send(request)
            if not self.conn.poll(timeout_s):
                raise ArmLost(f"no reply to {request[0]} within {timeout_s} s")
            return self.conn.recv()
        except (EOFError, OSError) as exc:
            raise ArmLost(f"arm worker gone ({exc or type(exc).__name__})") from None

    def kill(self) -> None:
        """End the worker now (its sockets close with it)."""
        self.conn.close()
        if self.proc.poll() is None:
            self.proc.kill()
        self.proc.wait()


@dataclass
class ArmOutputs:
    """Where the loop's observations go (the node publishes them)."""

    on_tool: Callable[[ToolState, float], None]  #: tool state, wall stamp (s)
    on_health: Callable[[], None]  #: the health changed: publish now


class ArmLoop:
    """Runs until stop is set or a fault; see the module docstring."""

    def __init__(self, cal: Calibration, host: str, commands: Latch, outputs: ArmOutputs,
                 health: Health) -> None:
        self.cal, self.host, self.commands, self.out, self.health = (
            cal, host, commands, outputs, health)
        self.dt = 1.0 / cal.robot.control_rate_hz
        self.shaper = Shaper(cal.limits, self.dt)
        self.clock = CaptureClock()
        self.fault: str | None = None
        self.reconnects = 0
        self.link: WorkerLink | None = None
        self._connected_once = False
        self._moving = False
        self._last_ts, self._last_ts_change = -math.inf, 0.0
        self._rate = Rate(cal.robot.control_rate_hz)

    # --- the loop ------------------------------------------------------------------------
    def run(self, stop: threading.Event) -> None:
        """Connect, cycle, and on a lost connection retry with back-off, until stop. The
        thread (and the worker process it starts, which inherits it) runs at raised
        priority where the system allows: its stop must not wait for a busy machine."""
        self.health.set(self.health.level, self.health.message, nice=raise_priority())
        backoff = Backoff()
        while not stop.is_set():
            try:
                self._connect()
                backoff.reset()
                self._cycle(stop)
            except ArmLost as exc:
                delay = backoff.next_delay()  # reported first: the clean-up can be slow
                self._report(ERROR, f"robot connection lost: {exc}; retry in {delay:.2f} s")
                self._drop()
                stop.wait(delay)
            except ArmFault as exc:
                self.fault = str(exc)
                self._report(ERROR, f"fault, stopped: {exc}")
                break
        self._shutdown()

    def _connect(self) -> None:
        self._report(WARN, f"connecting to the robot at {self.host}")
        self.link = WorkerLink()
        state = self._call(("connect", self.host, self.cal.robot.control_rate_hz),
                           CONNECT_TIMEOUT_S)
        self.reconnects += self._connected_once
        self._connected_once = True
        self._last_ts, self._last_ts_change = -math.inf, time.monotonic()
        self.shaper.reset()
        self._moving = False
        self._check(state)
        self._report(OK, "ready", reconnects=self.reconnects)

    def _cycle(self, stop: threading.Event) -> None:
        """Arm the RTDE watchdog, then one request per controller cycle until stop."""
        assert self.link is not None
        status, state = self.link.call(("watchdog", self.cal.robot.watchdog_hz), CALL_TIMEOUT_S)
        if status != "ok":
            raise ArmLost(f"could not arm the RTDE watchdog ({status}: {state})")
        self._rate = Rate(self.cal.robot.control_rate_hz)
        while self._rate.sleep(stop):
            tool = self._check(state)
            state = self._step(tool)

    def _step(self, tool: ToolState) -> dict:
        """One controller cycle: the request for the latest command; returns the state."""
        latest = self.commands.get(SILENCE_S)
        if latest is None:
            if self._moving:
                return self._stop_tool(tool) or self._call(("state",))
            return self._call(("kick",))
        command, seq = latest
        twist = self.shaper.shape(command, (tool.x, tool.y), seq)  # type: ignore[arg-type]
        self._moving = True
        xd = speedl_vector(self.cal, twist, tool)
        return self._call(("speedl", xd, self.cal.limits.max_linear_acceleration))

    def _call(self, request: tuple, timeout_s: float = CALL_TIMEOUT_S) -> dict:
        """One worker request; ArmLost if the connection is gone; error replies stop the
        tool and are reported, refusals too."""
        assert self.link is not None
        status, payload = self.link.call(request, timeout_s)
        if status == "error" and request[0] not in ("connect", "state"):
            self._report(ERROR, f"{request[0]} failed: {payload}")
            failed = payload
            status, payload = self.link.call(("state",), timeout_s)
            if status == "ok" and not payload.get("connected", True):  # type: ignore[union-attr]
                # gone: a speedStop would wait (2 s) for a controller that cannot hear it;
                # the armed RTDE watchdog stops the robot, and the loss is reported now
                raise ArmLost(f"RTDE disconnected ({request[0]} failed: {failed})")
            self._stop_tool()
            status, payload = self.link.call(("state",), timeout_s)
        if status == "error":
            raise ArmLost(str(payload))
        if status == "refused":
            self._report(WARN, f"controller refused {request[0]} (is the control script "
                               "running?)")
        return payload  # type: ignore[return-value]

    # --- checks --------------------------------------------------------------------------
    def _check(self, state: dict) -> ToolState:
        """Publish the tool; ArmLost if the link is down or stalled, ArmFault if the robot
        must not move."""
        if not state["connected"]:
            raise ArmLost("RTDE disconnected")
        now = time.monotonic()
        if state["timestamp"] != self._last_ts:
            self._last_ts, self._last_ts_change = state["timestamp"], now
        elif now - self._last_ts_change > STALL_S:
            raise ArmLost(f"no new RTDE data for {now - self._last_ts_change:.2f} s")
        tool = tool_state(self.cal, state["tcp_pose"], state["tcp_speed"])
        self.out.on_tool(tool, self.clock.stamp(state["timestamp"], state["read_wall"]))
        problem = self._robot_problem(state) or hold_error(self.cal, tool)
        if problem:
            raise ArmFault(problem)
        if state["runtime_state"] != 2:
            raise ArmLost("the RTDE control script is not running on the controller")
        self.health.set(self.health.level, self.health.message,
                        robot_mode=state["robot_mode"],
                        safety_mode=SAFETY_OK.get(state["safety_mode"], state["safety_mode"]),
                        protective_stop=False, late_cycles=self._rate.overruns,
                        **vars(self.shaper.counters))
        return tool

    def _robot_problem(self, state: dict) -> str | None:
        protective = bool(state["safety_status_bits"] & PROTECTIVE_STOP_BIT)
        safety = state["safety_mode"]
        if protective or safety not in SAFETY_OK:
            self.health.set(self.health.level, self.health.message, protective_stop=protective,
                            safety_mode=SAFETY_NAMES.get(safety, safety))
            return f"safety mode {SAFETY_NAMES.get(safety, safety)}" + (
                " (protective stop)" if protective else "")
        if state["robot_mode"] != ROBOT_RUNNING:
            return f"robot mode {state['robot_mode']}, not RUNNING (7)"
        return None

    # --- stopping ------------------------------------------------------------------------
    def stop_deceleration(self, tool: ToolState | None) -> float:
        """speedStop's deceleration (m/s^2, and rad/s^2 for the rotation): at least the
        calibrated one, harder if needed to stop within the RTDE watchdog's period (ur_rtde
        sends nothing while speedStop waits for the controller, so a longer stop would trip
        the watchdog)."""
        budget = max(0.02, 1.0 / self.cal.robot.watchdog_hz - 3 * self.dt)
        speeds = [abs(v) for v in self.shaper.previous]
        if tool is not None:
            speeds += [math.hypot(*tool.velocity[:2]), abs(tool.velocity[2])]
        return max(self.cal.limits.stop_deceleration, max(speeds) / budget)

    def _stop_tool(self, tool: ToolState | None = None) -> dict | None:
        """speedStop if the worker still answers (the RTDE watchdog covers the rest);
        returns the state after it, or None."""
        decel = self.stop_deceleration(tool)
        self._moving = False
        self.shaper.reset()
        if self.link is None:
            return None
        try:
            status, state = self.link.call(("stop", decel), 2.0)
        except ArmLost:
            return None
        return state if status != "error" else None  # type: ignore[return-value]

    def _drop(self) -> None:
        """Kill the worker: no command can follow; the watchdog stops the robot."""
        self._moving = False
        if self.link is not None:
            self.link.kill()
            self.link = None

    def _shutdown(self) -> None:
        """On stop or fault: stop the tool, end the script, close the connection."""
        if self.link is None:
            return
        self._stop_tool()
        try:
            self.link.call(("close",), 3.0)
        except ArmLost:
            pass
        self.link.kill()
        self.link = None

    def _report(self, level: int, message: str, **values: object) -> None:
        if self.health.set(level, message, **values):
            self.out.on_health()

