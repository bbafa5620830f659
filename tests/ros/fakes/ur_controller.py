"""A fake UR CB3 controller on loopback that the real ur_rtde library runs against unchanged.

What ur_rtde 1.6 needs from a controller, and what this serves (all on `_net.HOST`):

- Dashboard server (29999): the greeting line, `PolyscopeVersion` (ur_rtde parses
  major.minor; 3.x skips the remote-control check), `stop`, `running`, `robotmode`,
  `safetymode`, `programState`, `unlock protective stop`, ...
- RTDE (30004), protocol version 2: V (negotiate), v (controller version 3.15.8: a CB3,
  so 125 Hz), O (output recipe: types by name, NOT_FOUND otherwise), I (input recipes,
  numbered 1, 2, ... per connection as ur_rtde assumes; IN_USE when another connection
  holds a register), S/P (start/pause), U (data packages both ways, big-endian).
- Script interface (30003; 30002 too): ur_rtde uploads its URScript control program
  (`def rtde_control(): ... end`); the program then counts as running (runtime_state
  PLAYING, robot_status_bits bit 1).
- The control program itself, emulated: each 8 ms tick it reads input_int_register_0 as
  the command and answers on output_int_register_0 (1 ready, 2 done) exactly as the
  uploaded script does: realtime commands (speedl 10, ...) are processed every tick with
  "ready"; others once, then "done" until the client clears the command. speedl sets the
  tool velocity target (base frame, with its acceleration), speed_stop (15) decelerates,
  set_watchdog (35) arms the RTDE watchdog on input_int_register_0 (no update for
  1/f s: the program stops and so does the tool), stop script (255) ends the program.

The tool is kinematic: its velocity ramps to the target at the commanded acceleration and
its pose (base frame: position and rotation vector) integrates that velocity.
Tests read `events` (what arrived when), the tool pose, and can drop every connection
(`drop_connections`) or raise a protective stop. For the preflight check the controller can
also withhold what the check looks at: `start_programs = False` leaves an uploaded program
unstarted (as a controller in Local mode or with a popup open does), `rtde_every = n` sends
only every n-th RTDE data package (a slow stream).
"""

from __future__ import annotations

import math
import socket
import struct
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from ._net import Closing, Listener, read_exact, read_lines

DT = 0.008  #: controller period of a CB3 (s): 125 Hz
MAX_CATCH_UP_TICKS = 250  #: a late tick catches up at most this many cycles (2 s)
#: a tick this many cycles late (48 ms) follows a stall of the test's process, whose RTDE
#: reader has not read what came meanwhile: the watchdog is judged at the next tick
STALLED_TICKS = 6
VERSION = (3, 15, 8, 106339)  #: URControl version reported over RTDE
POLYSCOPE = "URSoftware 3.15.8.106339 (Jan 10 2024)"

# RTDE message types
V, VV, TEXT, DATA, OUTPUTS, INPUTS, START, PAUSE = 86, 118, 77, 85, 79, 73, 83, 80

_PACK = {"DOUBLE": ">d", "UINT32": ">I", "INT32": ">i", "UINT64": ">Q", "UINT8": ">B",
         "BOOL": ">?", "VECTOR6D": ">6d", "VECTOR3D": ">3d", "VECTOR6INT32": ">6i",
         "VECTOR6UINT32": ">6I"}
_OUTPUT_TYPES = {
    "timestamp": "DOUBLE", "actual_execution_time": "DOUBLE", "speed_scaling": "DOUBLE",
    "target_speed_fraction": "DOUBLE", "actual_momentum": "DOUBLE",
    "actual_main_voltage": "DOUBLE", "actual_robot_voltage": "DOUBLE",
    "actual_robot_current": "DOUBLE", "standard_analog_input0": "DOUBLE",
    "standard_analog_input1": "DOUBLE", "standard_analog_output0": "DOUBLE",
    "standard_analog_output1": "DOUBLE", "payload": "DOUBLE",
    "robot_mode": "INT32", "safety_mode": "INT32", "runtime_state": "UINT32",
    "robot_status_bits": "UINT32", "safety_status_bits": "UINT32", "safety_status": "INT32",
    "actual_digital_input_bits": "UINT64", "actual_digital_output_bits": "UINT64",
    "joint_mode": "VECTOR6INT32", "actual_tool_accelerometer": "VECTOR3D",
    "payload_cog": "VECTOR3D",
}
_VECTOR6 = ("target_q", "target_qd", "target_qdd", "target_current", "target_moment",
            "actual_q", "actual_qd", "actual_current", "joint_control_output",
            "actual_TCP_pose", "actual_TCP_speed", "actual_TCP_force", "target_TCP_pose",
            "target_TCP_speed", "joint_temperatures", "actual_joint_voltage",
            "payload_inertia", "ft_raw_wrench")
_OUTPUT_TYPES.update({name: "VECTOR6D" for name in _VECTOR6})
_INPUT_TYPES = {"external_force_torque": "VECTOR6D", "speed_slider_mask": "UINT32",
                "speed_slider_fraction": "DOUBLE", "standard_digital_output_mask": "UINT8",
                "standard_digital_output": "UINT8", "configurable_digital_output_mask": "UINT8",
                "configurable_digital_output": "UINT8", "tool_digital_output_mask": "UINT8",
                "tool_digital_output": "UINT8"}
for _i in range(48):
    _OUTPUT_TYPES[f"output_int_register_{_i}"] = "INT32"
    _OUTPUT_TYPES[f"output_double_register_{_i}"] = "DOUBLE"
    _INPUT_TYPES[f"input_int_register_{_i}"] = "INT32"
    _INPUT_TYPES[f"input_double_register_{_i}"] = "DOUBLE"

#: commands of ur_rtde's control script that are processed every cycle ("realtime")
REALTIME = {24, 11, 9, 10, 6, 25, 26, 27, 38, 58, 66, 67, 68, 69, 70, 71}
SPEEDL, SPEED_STOP, STOPL, PROTECTIVE_STOP, SET_WATCHDOG, STOP_SCRIPT = 10, 15, 33, 31, 35, 255
ROBOT_RUNNING, SAFETY_NORMAL, SAFETY_PROTECTIVE_STOP = 7, 1, 3
ROBOT_MODES = {-1: "NO_CONTROLLER", 0: "DISCONNECTED", 1: "CONFIRM_SAFETY", 2: "BOOTING",
               3: "POWER_OFF", 4: "POWER_ON", 5: "IDLE", 6: "BACKDRIVE", 7: "RUNNING"}
PLAYING, STOPPED = 2, 1


@dataclass(frozen=True)
class Event:
    """Something the controller saw: monotonic time (s), kind, details."""

    t: float
    kind: str
    data: tuple = ()


def _frame(msg_type: int, payload: bytes = b"") -> bytes:
    return struct.pack(">HB", len(payload) + 3, msg_type) + payload


def rotvec_to_matrix(r: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (Rodrigues)."""
    angle = float(np.linalg.norm(r))
    if angle < 1e-12:
        return np.eye(3)
    k = r / angle
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(angle) * kx + (1 - math.cos(angle)) * kx @ kx


def matrix_to_rotvec(m: np.ndarray) -> np.ndarray:
    """Rotation vector of a rotation matrix, through its unit quaternion (Shepperd)."""
    tr = float(np.trace(m))
    i = int(np.argmax([tr, m[0, 0], m[1, 1], m[2, 2]]))
    if i == 0:
        s = math.sqrt(1 + tr) * 2
        q = [s / 4, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    else:
        a, b, c = (i - 1, i % 3, (i + 1) % 3)
        s = math.sqrt(1 + m[a, a] - m[b, b] - m[c, c]) * 2
        q = [0.0] * 4
        q[0] = (m[c, b] - m[b, c]) / s
        q[1 + a], q[1 + b], q[1 + c] = s / 4, (m[b, a] + m[a, b]) / s, (m[c, a] + m[a, c]) / s
    w, v = q[0], np.array(q[1:])
    if w < 0:
        w, v = -w, -v
    n = float(np.linalg.norm(v))
    return np.zeros(3) if n < 1e-12 else v / n * 2 * math.atan2(n, w)


@dataclass
class Tool:
    """Kinematic TCP in the base frame: pose [x, y, z, rx, ry, rz] (m, rotation vector) and
    velocity [vx, vy, vz, wx, wy, wz] (m/s, rad/s) ramping to `target` at `accel`."""

    pose: np.ndarray
    velocity: np.ndarray = field(default_factory=lambda: np.zeros(6))
    target: np.ndarray = field(default_factory=lambda: np.zeros(6))
    accel: float = 0.5  #: m/s^2 and rad/s^2

    def step(self, dt: float) -> None:
        """Ramp the velocity towards the target and integrate the pose over dt (s)."""
        for part in (slice(0, 3), slice(3, 6)):
            dv = self.target[part] - self.velocity[part]
            norm = float(np.linalg.norm(dv))
            limit = self.accel * dt
            self.velocity[part] += dv if norm <= limit else dv * (limit / norm)
        self.pose[:3] += self.velocity[:3] * dt
        rot = rotvec_to_matrix(self.velocity[3:] * dt) @ rotvec_to_matrix(self.pose[3:])
        self.pose[3:] = matrix_to_rotvec(rot)


class RtdeSession:
    """One RTDE client connection: its recipes and whether it streams."""

    def __init__(self, sock: socket.socket) -> None:
        self.sock = sock
        self.lock = threading.Lock()
        self.outputs: list[str] = []
        self.output_types: list[str] = []
        self.period_ticks = 1
        self.started = False
        self.inputs: dict[int, tuple[list[str], list[str]]] = {}

    def send(self, msg_type: int, payload: bytes = b"") -> None:
        """Send one message (thread-safe); errors are the reader thread's to notice."""
        with self.lock:
            try:
                self.sock.sendall(_frame(msg_type, payload))
            except OSError:
                pass


class FakeURController(Closing):
    """The fake controller. Use as a context manager, or call close()."""

    def __init__(self, pose: tuple[float, ...] = (0.4, 0.0, 0.2, math.pi, 0.0, 0.0),
                 rtde_port: int = 30004, script_port: int = 30003,
                 secondary_port: int = 30002, dashboard_port: int = 29999) -> None:
        self.lock = threading.RLock()
        self.events: list[Event] = []
        self.tool = Tool(np.array(pose, dtype=float))
        self.robot_mode, self.safety_mode = ROBOT_RUNNING, SAFETY_NORMAL
        self.program_running = False
        self.start_programs = True  #: False: an uploaded program is not started
        self.rtde_every = 1  #: send every n-th of a client's data packages (n > 1: slow)
        self.scripts: list[str] = []  #: every program uploaded, in full
        self.watchdog_hz = 0.0  #: armed RTDE watchdog (0: off)
        self._executing = False
        self._stopping = False
        self._last_cmd_update = math.inf
        self._in_int: dict[int, int] = {}
        self._in_double: dict[int, float] = {}
        self._out_int: dict[int, int] = {}
        self._owners: dict[str, RtdeSession] = {}  #: input register -> session using it
        self._sessions: list[RtdeSession] = []
        self._ticks = 0
        self._stop = threading.Event()
        self._listeners = [Listener(rtde_port, self._serve_rtde, "rtde"),
                           Listener(script_port, self._serve_script, "script"),
                           Listener(secondary_port, self._serve_script, "secondary"),
                           Listener(dashboard_port, self._serve_dashboard, "dashboard")]
        self._thread = threading.Thread(target=self._run, name="fake-ur-tick", daemon=True)
        self._thread.start()

    # --- the test-facing API ------------------------------------------------------------
    def close(self) -> None:
        """Stop ticking and close every socket."""
        self._stop.set()
        for listener in self._listeners:
            listener.close()
        self._thread.join(timeout=2.0)

    def log(self, kind: str, *data: object) -> None:
        """Append an event stamped now."""
        with self.lock:
            self.events.append(Event(time.monotonic(), kind, tuple(data)))

    def events_of(self, kind: str, since: float = -math.inf) -> list[Event]:
        """Events of one kind at or after `since` (monotonic s)."""
        with self.lock:
            return [e for e in self.events if e.kind == kind and e.t >= since]

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float, what: str) -> None:
        """Poll predicate until it holds; AssertionError naming `what` on timeout."""
        deadline = time.monotonic() + timeout_s
        while not predicate():
            assert time.monotonic() < deadline, f"fake UR: timed out waiting for {what}"
            time.sleep(0.005)

    def tool_pose(self) -> np.ndarray:
        """The TCP pose in the base frame [x, y, z, rx, ry, rz]."""
        with self.lock:
            return self.tool.pose.copy()

    def tool_velocity(self) -> np.ndarray:
        """The TCP velocity in the base frame [vx, vy, vz, wx, wy, wz]."""
        with self.lock:
            return self.tool.velocity.copy()

    def drop_connections(self, refuse_s: float = 0.0) -> None:
        """Close every client socket; refuse new connections for refuse_s seconds."""
        self.log("drop", refuse_s)
        for listener in self._listeners:
            if refuse_s > 0:
                listener.pause()
            else:
                listener.drop_clients()
        if refuse_s > 0:
            threading.Timer(refuse_s, self._resume).start()

    def _resume(self) -> None:
        if not self._stop.is_set():
            for listener in self._listeners:
                listener.resume()
            self.log("listening")

    def protective_stop(self) -> None:
        """Raise a protective stop: the tool stops, the program pauses."""
        with self.lock:
            self.safety_mode = SAFETY_PROTECTIVE_STOP
            self.tool.target[:] = 0.0
            self.tool.velocity[:] = 0.0
            self.program_running = False
        self.log("protective_stop")

    # --- RTDE --------------------------------------------------------------------------
    def _serve_rtde(self, sock: socket.socket) -> None:
        session = RtdeSession(sock)
        with self.lock:
            self._sessions.append(session)
        self.log("rtde_connect")
        try:
            while True:
                size, msg_type = struct.unpack(">HB", read_exact(sock, 3))
                self._handle_rtde(session, msg_type, read_exact(sock, size - 3))
        except (ConnectionError, OSError):
            pass
        finally:
            with self.lock:
                self._sessions.remove(session)
                for name in [n for n, s in self._owners.items() if s is session]:
                    del self._owners[name]
            self.log("rtde_disconnect")

    def _handle_rtde(self, session: RtdeSession, msg_type: int, payload: bytes) -> None:
        if msg_type == V:
            session.send(V, struct.pack(">B", int(payload == struct.pack(">H", 2))))
        elif msg_type == VV:
            session.send(VV, struct.pack(">4I", *VERSION))
        elif msg_type == OUTPUTS:
            self._setup_outputs(session, payload)
        elif msg_type == INPUTS:
            self._setup_inputs(session, payload)
        elif msg_type == START:
            session.started = True
            session.send(START, b"\x01")
        elif msg_type == PAUSE:
            session.started = False
            session.send(PAUSE, b"\x01")
        elif msg_type == DATA:
            self._receive_inputs(session, payload)

    def _setup_outputs(self, session: RtdeSession, payload: bytes) -> None:
        (frequency,) = struct.unpack(">d", payload[:8])
        names = [n for n in payload[8:].decode().split(",") if n]
        types = [_OUTPUT_TYPES.get(n, "NOT_FOUND") for n in names]
        session.outputs, session.output_types = names, types
        session.period_ticks = max(1, round(1.0 / (frequency * DT))) if frequency > 0 else 1
        session.send(OUTPUTS, b"\x01" + ",".join(types).encode())

    def _setup_inputs(self, session: RtdeSession, payload: bytes) -> None:
        names = [n for n in payload.decode().split(",") if n]
        with self.lock:
            busy = any(self._owners.get(n, session) is not session for n in names)
            types = ["IN_USE" if busy else _INPUT_TYPES.get(n, "NOT_FOUND") for n in names]
            if not busy:
                self._owners.update({n: session for n in names})
        recipe = len(session.inputs) + 1
        session.inputs[recipe] = (names, types)
        session.send(INPUTS, bytes([recipe]) + ",".join(types).encode())

    def _receive_inputs(self, session: RtdeSession, payload: bytes) -> None:
        recipe = payload[0]
        if recipe not in session.inputs:
            return
        names, types = session.inputs[recipe]
        offset, values = 1, {}
        for name, kind in zip(names, types, strict=True):
            fmt = struct.Struct(_PACK[kind])
            if offset + fmt.size > len(payload):
                break  # ur_rtde sends only the values a command uses
            value = fmt.unpack_from(payload, offset)
            values[name] = value[0] if len(value) == 1 else value
            offset += fmt.size
        self._apply_inputs(values)

    def _apply_inputs(self, values: dict[str, object]) -> None:
        with self.lock:
            for name, value in values.items():
                index = int(name.rsplit("_", 1)[1]) if name.startswith("input_") else -1
                if name.startswith("input_int_register_"):
                    self._in_int[index] = int(value)  # type: ignore[call-overload]
                elif name.startswith("input_double_register_"):
                    self._in_double[index] = float(value)  # type: ignore[arg-type]
            if "input_int_register_0" not in values:
                return
            now = time.monotonic()
            if self.program_running and now - self._last_cmd_update > 0.05:
                self.events.append(Event(now, "input_gap", (now - self._last_cmd_update,)))
            self._last_cmd_update = now
            cmd = self._in_int[0]
            doubles = tuple(self._in_double.get(i, 0.0) for i in range(8))
        if cmd:
            self.log("command", cmd, doubles)

    # --- script and dashboard ------------------------------------------------------------
    def _serve_script(self, sock: socket.socket) -> None:
        self.log("script_connect")
        text = ""
        while True:
            chunk = sock.recv(65536)
            if not chunk:
                return
            text += chunk.decode(errors="replace")
            if text.startswith("def ") and text.rstrip().splitlines()[-1].strip() == "end":
                self._start_program(text)
                text = ""
            elif not text.startswith("def") and text.endswith("\n"):
                self.log("script_command", text)
                text = ""

    def _start_program(self, text: str) -> None:
        with self.lock:
            self.scripts.append(text)
            if not self.start_programs:
                self.events.append(Event(time.monotonic(), "program_not_started"))
                return
            self.program_running = True
            self._executing = self._stopping = False
            self.watchdog_hz = 0.0
            self._last_cmd_update = time.monotonic()
            self._out_int[0] = 1
        self.log("program_started", len(text))

    def _serve_dashboard(self, sock: socket.socket) -> None:
        sock.sendall(b"Connected: Universal Robots Dashboard Server\n")
        for line in read_lines(sock):
            command = line.decode().strip()
            self.log("dashboard", command)
            sock.sendall((self._dashboard_reply(command) + "\n").encode())

    def _dashboard_reply(self, command: str) -> str:
        with self.lock:
            running = self.program_running
            if command == "stop":
                self.program_running = False
            elif command == "unlock protective stop":
                self.safety_mode = SAFETY_NORMAL
        replies = {
            "PolyscopeVersion": POLYSCOPE,
            "robotmode": f"Robotmode: {ROBOT_MODES.get(self.robot_mode, self.robot_mode)}",
            "safetymode": "Safetymode: NORMAL" if self.safety_mode == SAFETY_NORMAL
            else "Safetymode: PROTECTIVE_STOP",
            "running": f"Program running: {str(running).lower()}",
            "programState": ("PLAYING" if running else "STOPPED") + " rtde_control",
            "stop": "Stopped" if running else "Failed to execute: stop",
            "unlock protective stop": "Protective stop releasing",
            "close popup": "closing popup",
            "close safety popup": "closing safety popup",
            "get robot model": "UR5",
            "is in remote control": "true",
        }
        return replies.get(command, f"could not understand: '{command}'")

    # --- the controller cycle -----------------------------------------------------------
    def _run(self) -> None:
        """Tick every DT on the wall clock. A real controller never falls behind, but this
        thread shares the test's process and machine: late, one tick catches the missed
        ones up (the tool's motion, the clock in `timestamp`) and sends one data package
        per client rather than a burst of them."""
        start, done = time.monotonic(), 0
        while not self._stop.is_set():
            due = int((time.monotonic() - start) / DT) + 1
            if due > done:
                self._tick(min(due - done, MAX_CATCH_UP_TICKS))
                done = due
            self._stop.wait(max(0.0, start + due * DT - time.monotonic()))

    def _tick(self, n: int = 1) -> None:
        """n controller cycles at once (n > 1: this thread was late)."""
        with self.lock:
            before = self._ticks
            self._ticks += n
            if n <= STALLED_TICKS:  # after a stall the inputs that came are still unread
                self._check_watchdog()
            if self.program_running:
                self._script_cycle()
            else:
                self.tool.target[:] = 0.0  # no program, no motion
            for _ in range(n):
                self.tool.step(DT)
            sessions = list(self._sessions)
            values = self._outputs()
        for session in sessions:
            every = session.period_ticks * self.rtde_every
            if session.started and self._ticks // every > before // every:
                session.send(DATA, b"\x01" + self._pack(session, values))

    def _check_watchdog(self) -> None:
        if self.program_running and self.watchdog_hz > 0:
            late = time.monotonic() - self._last_cmd_update
            if late > 1.0 / self.watchdog_hz:
                self.program_running = False
                self.tool.target[:] = 0.0
                self.tool.accel = max(self.tool.accel, 5.0)
                self.log("watchdog_fired", late)

    def _script_cycle(self) -> None:
        """One cycle of the control script's main loop."""
        cmd = self._in_int.get(0, 0)
        if cmd == STOP_SCRIPT:
            self.program_running = False
            self.tool.target[:] = 0.0
            self.log("program_stopped")
        elif cmd in REALTIME:
            self._process(cmd)
            self._out_int[0] = 1
        elif cmd == 0:
            self._executing = False
            self._out_int[0] = 1
        elif not self._executing:
            self._process(cmd)
            self._executing = True
            self._stopping = cmd in (SPEED_STOP, STOPL)
            if not self._stopping:
                self._out_int[0] = 2
        elif self._stopping and not np.any(self.tool.velocity):
            self._stopping = False  # stopl() returns once the tool is at rest
            self._out_int[0] = 2

    def _process(self, cmd: int) -> None:
        d = [self._in_double.get(i, 0.0) for i in range(8)]
        if cmd == SPEEDL:
            self.tool.target[:] = d[:6]
            self.tool.accel = d[6]
        elif cmd in (SPEED_STOP, STOPL):
            self.tool.target[:] = 0.0
            self.tool.accel = d[0]
        elif cmd == SET_WATCHDOG:
            self.watchdog_hz = d[0]
            self._last_cmd_update = time.monotonic()
            self.log("watchdog_armed", d[0])
        elif cmd == PROTECTIVE_STOP:
            threading.Thread(target=self.protective_stop, daemon=True).start()

    def _outputs(self) -> dict[str, object]:
        running = self.program_running
        protective = self.safety_mode == SAFETY_PROTECTIVE_STOP
        values: dict[str, object] = {
            "timestamp": self._ticks * DT, "actual_TCP_pose": tuple(self.tool.pose),
            "target_TCP_pose": tuple(self.tool.pose), "actual_TCP_speed": tuple(
                self.tool.velocity), "target_TCP_speed": tuple(self.tool.target),
            "robot_mode": self.robot_mode, "safety_mode": self.safety_mode,
            "runtime_state": PLAYING if running else STOPPED,
            "robot_status_bits": 0b1 | (0b10 if running else 0),
            "safety_status_bits": 0b100 if protective else 0b1,
            "speed_scaling": 1.0, "target_speed_fraction": 1.0,
        }
        for i, v in self._out_int.items():
            values[f"output_int_register_{i}"] = v
        return values

    @staticmethod
    def _pack(session: RtdeSession, values: dict[str, object]) -> bytes:
        out = bytearray()
        for name, kind in zip(session.outputs, session.output_types, strict=True):
            fmt = _PACK[kind]
            value = values.get(name, 0)
            count = int(fmt[1]) if fmt[1].isdigit() else 1
            if count > 1:
                value = tuple(value) if isinstance(value, tuple) else (0,) * count
                out += struct.pack(fmt, *value)
            else:
                out += struct.pack(fmt, value)
        return bytes(out)
