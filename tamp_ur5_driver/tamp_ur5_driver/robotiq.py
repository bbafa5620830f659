"""Robotiq 2F gripper through the Robotiq URCap's socket on the robot (no ROS here).

The URCap serves an ASCII protocol on TCP port 63352 of the controller: `SET VAR value
[VAR value ...]\\n` answered `ack`, and `GET VAR\\n` answered `VAR value`. Registers: ACT
(activate), GTO (go to), POS (requested position 0 = open .. 255 = closed; GET POS is the
actual one), SPE and FOR (speed and force, 0-255), STA (3 = activated), OBJ (object
detection), FLT (fault).

The planner commands a finger velocity (m/s per finger; < 0 closes). `GripperLoop`
turns it into Robotiq moves: closing goes to POS 255, opening to POS 0, at the SPE that
matches the speed; zero, or no command for 0.1 s, holds the current position. The finger
opening (m per finger, 0 = closed) is read back at rate_hz.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable

from tamp_planner.ros.priority import raise_priority

from .calibration import GripperCalibration, Limits
from .limits import clamp_finger
from .runtime import ERROR, OK, WARN, Backoff, Health, Latch, Rate

SILENCE_S = 0.1  #: no gripper command for this long: hold position
MOVE_EPS = 1e-4  #: m/s, finger speeds below this hold position
ACTIVATION_TIMEOUT_S = 10.0


class RobotiqError(Exception):
    """The gripper socket failed or answered nonsense."""


class RobotiqClient:
    """One connection to the URCap gripper socket; every call has a timeout."""

    def __init__(self, host: str, port: int, timeout_s: float = 1.0) -> None:
        try:
            self.sock = socket.create_connection((host, port), timeout=timeout_s)
        except OSError as exc:
            raise RobotiqError(f"cannot connect to {host}:{port}: {exc}") from None
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self._buffer = b""

    def _request(self, line: str) -> str:
        try:
            self.sock.sendall(line.encode() + b"\n")
            while b"\n" not in self._buffer:
                chunk = self.sock.recv(1024)
                if not chunk:
                    raise RobotiqError("gripper socket closed")
                self._buffer += chunk
        except OSError as exc:
            raise RobotiqError(f"gripper socket: {exc}") from None
        reply, self._buffer = self._buffer.split(b"\n", 1)
        return reply.decode(errors="replace").strip()

    def set(self, **registers: int) -> None:
        """SET registers (name=value, sent in the given order); expects `ack`."""
        fields = " ".join(f"{name} {int(value)}" for name, value in registers.items())
        reply = self._request(f"SET {fields}")
        if reply != "ack":
            raise RobotiqError(f"SET {fields}: answered {reply!r}")

    def get(self, name: str) -> int:
        """GET one register's integer value."""
        reply = self._request(f"GET {name}")
        parts = reply.split()
        if len(parts) != 2 or parts[0] != name or not parts[1].lstrip("-").isdigit():
            raise RobotiqError(f"GET {name}: answered {reply!r}")
        return int(parts[1])

    def activate(self, timeout_s: float = ACTIVATION_TIMEOUT_S) -> None:
        """Activate unless already active (STA 3); waits for STA 3."""
        if self.get("STA") == 3:
            return
        self.set(ACT=1)
        deadline = time.monotonic() + timeout_s
        while self.get("STA") != 3:
            if time.monotonic() > deadline:
                raise RobotiqError(f"not activated within {timeout_s} s")
            time.sleep(0.05)

    def close(self) -> None:
        """Close the socket."""
        self.sock.close()


def speed_register(speed: float, cal: GripperCalibration) -> int:
    """SPE (0-255) for a finger speed (m/s per finger), clipped to the gripper's range."""
    lo, hi = cal.speed_range
    return int(round(255 * min(max((speed - lo) / (hi - lo), 0.0), 1.0)))


def opening(position: int, cal: GripperCalibration) -> float:
    """Finger opening (m per finger, 0 = closed) of a POS register value (0 = open)."""
    return cal.max_opening * (1.0 - min(max(position, 0), 255) / 255.0)


class GripperLoop:
    """Polls the gripper and carries out the latest finger command, reconnecting with
    back-off; never raises."""

    def __init__(self, cal: GripperCalibration, limits: Limits, host: str, commands: Latch,
                 on_fingers: Callable[[float, float], None], health: Health,
                 on_health: Callable[[], None]) -> None:
        self.cal, self.limits, self.host, self.commands = cal, limits, host, commands
        self.on_fingers, self.health, self.on_health = on_fingers, health, on_health
        self.clamped = 0
        self._sent: tuple[int, int] | None = None
        self._hold: int | None = None  #: the position held while there is no motion command
        self._last: tuple[float, float] | None = None  #: (monotonic s, opening m)

    def run(self, stop: threading.Event) -> None:
        """Until stop: connect, activate, serve; on failure report and retry. Runs at
        raised priority where the system allows (its hold must not wait for a busy machine)."""
        self.health.set(self.health.level, self.health.message, nice=raise_priority())
        backoff = Backoff()
        while not stop.is_set():
            client = None
            try:
                self._report(WARN, f"connecting to the gripper at {self.host}:{self.cal.port}")
                client = RobotiqClient(self.host, self.cal.port)
                client.activate()
                backoff.reset()
                self._report(OK, "ready")
                self._serve(client, stop)
            except RobotiqError as exc:
                delay = backoff.next_delay()
                self._report(ERROR, f"gripper: {exc}; retry in {delay:.2f} s")
                stop.wait(delay)
            finally:
                if client is not None:
                    client.close()
                self._sent = self._hold = None

    def _serve(self, client: RobotiqClient, stop: threading.Event) -> None:
        rate = Rate(self.cal.rate_hz)
        while rate.sleep(stop):
            position = client.get("POS")
            self._publish(position)
            target = self._target(position)
            if target != self._sent:
                client.set(POS=target[0], SPE=target[1], FOR=self.cal.force, GTO=1)
                self._sent = target
        try:  # hold where it is on the way out
            client.set(POS=client.get("POS"), GTO=1)
        except RobotiqError:
            pass

    def command(self, rate: float) -> None:
        """A finger velocity command (m/s per finger; finite): clamped, counted, latched."""
        rate, clamped = clamp_finger(rate, self.limits)
        self.clamped += clamped
        self.commands.set(rate)

    def _target(self, position: int) -> tuple[int, int]:
        """(POS, SPE) to request for the latest command at the actual position."""
        latest = self.commands.get(SILENCE_S)
        rate = 0.0 if latest is None else float(latest[0])  # type: ignore[arg-type]
        if abs(rate) < MOVE_EPS:
            if self._hold is None:
                self._hold = position
            return self._hold, self._sent[1] if self._sent else 0
        self._hold = None
        return (255 if rate < 0 else 0), speed_register(abs(rate), self.cal)

    def _publish(self, position: int) -> None:
        now, value = time.monotonic(), opening(position, self.cal)
        velocity = 0.0
        if self._last is not None and now > self._last[0]:
            velocity = (value - self._last[1]) / (now - self._last[0])
        self._last = (now, value)
        self.health.set(self.health.level, self.health.message, position=position,
                        clamped_commands=self.clamped)
        self.on_fingers(value, velocity)

    def _report(self, level: int, message: str) -> None:
        if self.health.set(level, message):
            self.on_health()
