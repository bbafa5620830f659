"""A fake Robotiq 2F-85 behind the Robotiq URCap's gripper socket (TCP 63352, loopback).

Protocol as the URCap serves it: `SET VAR value [VAR value ...]\\n` -> `ack`,
`GET VAR\\n` -> `VAR value`, anything else -> `?`. Registers: ACT, GTO, POS (SET: the
requested position; GET: the actual one, 0 open .. 255 closed), SPE, FOR, STA (0 reset,
1 activating, 3 active), PRE (echo of the requested position), OBJ (0 moving, 3 at the
requested position), FLT. Once active and with GTO 1, the fingers travel towards the
requested position at a speed set by SPE (20-150 mm/s of the 85 mm stroke). A new fake
is not activated (STA 0), as a gripper after power-up; `activated=True` starts it active
(STA 3), as one activated since.
"""

from __future__ import annotations

import socket
import threading
import time

from ._net import Closing, Listener, read_lines

STROKE_M = 0.085
SPEED_RANGE = (0.020, 0.150)  #: stroke speed at SPE 0 and 255 (m/s)


class FakeRobotiq(Closing):
    """The gripper and its socket. Use as a context manager, or call close()."""

    def __init__(self, port: int = 63352, position: int = 0, activation_s: float = 0.2,
                 activated: bool = False) -> None:
        self.lock = threading.Lock()
        self.registers = {"ACT": int(activated), "GTO": 0, "PRE": position, "SPE": 0, "FOR": 0,
                          "STA": 3 if activated else 0, "OBJ": 3, "FLT": 0, "ATR": 0}
        self.position = float(position)
        self.activation_s = activation_s
        self.sets: list[tuple[float, dict[str, int]]] = []  #: every SET: (monotonic s, values)
        self._activated_at: float | None = None
        self._t = time.monotonic()
        self._listener = Listener(port, self._serve, "robotiq")

    def close(self) -> None:
        """Close the socket."""
        self._listener.close()

    def drop_connections(self) -> None:
        """Close every client connection."""
        self._listener.drop_clients()

    def actual_position(self) -> int:
        """The fingers' position register now (0 open .. 255 closed)."""
        with self.lock:
            self._advance()
            return round(self.position)

    def _advance(self) -> None:
        """Move the fingers for the time since the last call (lock held)."""
        now = time.monotonic()
        dt, self._t = now - self._t, now
        r = self.registers
        if self._activated_at is not None and now - self._activated_at >= self.activation_s:
            r["STA"] = 3
        if r["STA"] != 3 or not r["GTO"]:
            return
        lo, hi = SPEED_RANGE
        rate = (lo + (hi - lo) * r["SPE"] / 255) / STROKE_M * 255  # register units per s
        step = r["PRE"] - self.position
        self.position += max(-rate * dt, min(rate * dt, step))
        r["OBJ"] = 3 if abs(r["PRE"] - self.position) < 0.5 else 0

    def _serve(self, sock: socket.socket) -> None:
        for line in read_lines(sock):
            sock.sendall(self._reply(line.decode(errors="replace").split()).encode() + b"\n")

    def _reply(self, words: list[str]) -> str:
        with self.lock:
            self._advance()
            if len(words) == 2 and words[0] == "GET" and (words[1] in self.registers
                                                         or words[1] == "POS"):
                value = round(self.position) if words[1] == "POS" else self.registers[words[1]]
                return f"{words[1]} {value}"
            if words[:1] == ["SET"] and len(words) % 2 == 1 and len(words) > 1:
                return self._set(dict(zip(words[1::2], words[2::2], strict=True)))
            return "?"

    def _set(self, values: dict[str, str]) -> str:
        if not all(v.isdigit() for v in values.values()):
            return "?"
        parsed = {("PRE" if k == "POS" else k): int(v) for k, v in values.items()}
        if not set(parsed) <= set(self.registers):
            return "?"
        self.sets.append((time.monotonic(), dict(parsed)))
        if parsed.get("ACT") == 1 and not self.registers["ACT"]:
            self._activated_at = time.monotonic()
            self.registers["STA"] = 1
        if parsed.get("ACT") == 0:
            self._activated_at = None
            self.registers["STA"] = 0
        self.registers.update(parsed)
        return "ack"
